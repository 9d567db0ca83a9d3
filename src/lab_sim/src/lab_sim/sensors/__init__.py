"""lab_sim's simulated sensors: XTion-like depth cameras, the Hokuyo laser and their noise.

- ``camera``: render + back-project + PointCloud2 packing (openni2 layout, point_step 32)
- ``laser``: rayTestBatch Hokuyo URG-04LX + LaserScan
- ``noise``: depth sigma(z), laser range noise, the Hawk's deterministic bias field
- ``make_sensors(world, noise_cfg, rng)``: the publisher objects the bridge drives with
  ``maybe_publish(sim_time)``
"""
from lab_sim.sensors.publishers import CloudSensor, ScanSensor, make_sensors  # noqa: F401
