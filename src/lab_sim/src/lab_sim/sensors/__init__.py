"""lab_sim's simulated sensors: XTion-like depth cameras, the Hokuyo laser and their noise.

For the bridge::

    camera.init_renderer(client)              # right after pybullet.connect, before any body
    sensors = make_sensors(world, noise_cfg, rng)   # after rospy.init_node
    for s in sensors: s.maybe_publish(sim_time)     # every loop iteration (s, float)

(``make_sensors``, ``CloudSensor`` and ``ScanSensor`` are in ``lab_sim.sensors.ros_io``.)

Topics (each at its own sim-time rate from lab.yaml, rendered only while subscribed):
``/hawk/depth_registered/points`` (frame ``hawk_rgb_optical_frame``) and
``/rose/eye/depth_registered/points`` (``rose/eye_rgb_optical_frame``): sensor_msgs/PointCloud2,
organized 640x480, x y z rgb float32 at offsets 0 4 8 16, point_step 32 (openni2 /
pcl::PointXYZRGB layout), NaN where there is no return or z is outside [near, far];
``/rose/scan`` (``rose/laser_link``): sensor_msgs/LaserScan, 682 beams of 2*pi/1024, +inf = no
return within range_max.

ROS-free building blocks (no master needed):

- ``camera``: ``render(client, T_map_optical, cfg) -> (xyz (H, W, 3) float32, rgb uint8)``,
  ``camera_config``, ``init_renderer``
- the PointCloud2 packing is ``ros_helpers.clouds`` (``to_cloud_msg``, ``from_cloud_msg``, ``pack_points``)
- ``laser``: ``scan(client, T_map_laser, cfg, rng=None, noise_cfg=None, ignore_bodies=())``,
  ``laser_config``, ``scan_angles``, ``to_scan_msg``
- ``noise``: ``noise_configs``, ``depth_sigma``, ``add_depth_noise``, ``add_laser_noise``,
  ``hawk_bias_offset``, ``apply_hawk_bias``
- ``testing``: small pybullet scenes and ``look_at`` poses for tests and benchmarks
"""
