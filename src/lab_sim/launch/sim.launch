<launch>
  <!-- The simulated lab alone: the lab_sim bridge (pybullet physics + youbot driver topics for
       /dummy and /rose, /clock, ground truth, reset/place services, sensors) and one
       robot_state_publisher per robot. Headless by default. The node's parameters:
       config/lab_sim.yaml (units there), then the args below; the lab itself is the lab file. -->
  <arg name="gui" default="false" doc="open the pybullet GUI (needs a display); false = pybullet DIRECT"/>
  <arg name="rviz" default="false" doc="start RViz with lab_sim's config (robots, clouds, scan, tf)"/>
  <arg name="seed" default="0" doc="seed of every noise generator and of the object's random spawn"/>
  <arg name="noise" default="true" doc="base odometry, depth, laser and hawk noise on (true) or exact sensors and motion (false)"/>
  <arg name="real_time_factor" default="1.0" doc="simulation speed: 1 = real time, X = X times real time, 0 = as fast as possible"/>
  <arg name="object_x" default="nan" doc="object spawn x in map [m]; nan = lab.yaml's spawn"/>
  <arg name="object_y" default="nan" doc="object spawn y in map [m]; nan = lab.yaml's spawn"/>
  <arg name="object_yaw" default="nan" doc="object spawn yaw in map [rad]; nan = lab.yaml's spawn yaw"/>
  <arg name="rose_x" default="nan" doc="Rose's start x in map [m] (with rose_y); nan = lab.yaml's robots.rose.base"/>
  <arg name="rose_y" default="nan" doc="Rose's start y in map [m] (with rose_x); nan = lab.yaml's"/>
  <arg name="rose_yaw" default="nan" doc="Rose's start yaw in map [rad]; nan = lab.yaml's"/>
  <arg name="rviz_config" default="$(find lab_sim)/rviz/lab.rviz" doc="RViz config (robots, tf, clouds, scan, Rose's estimated and true pose, the signal light, the handover point)"/>
  <arg name="config" default="$(find lab_sim)/config/lab.yaml" doc="lab description file"/>

  <param name="/use_sim_time" value="true"/>

  <node name="lab_sim" pkg="lab_sim" type="lab_sim" output="screen" required="true">
    <rosparam command="load" file="$(find lab_sim)/config/lab_sim.yaml"/>
    <param name="config" value="$(arg config)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="noise" value="$(arg noise)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="gui" value="$(arg gui)"/>
    <param name="object_x" value="$(arg object_x)"/>
    <param name="object_y" value="$(arg object_y)"/>
    <param name="object_yaw" value="$(arg object_yaw)"/>
    <param name="rose_x" value="$(arg rose_x)"/>
    <param name="rose_y" value="$(arg rose_y)"/>
    <param name="rose_yaw" value="$(arg rose_yaw)"/>
  </node>

  <!-- robot_description straight from youbot_lab_description.urdf (same as `rosrun youbot_lab_description youbot_lab_urdf <robot>`):
       rosrun's package lookup cost 1.6 s of the launch's 4.7 s parse per description on a loaded
       machine, paid at every fresh lab of bench/system_test.py -->
  <!-- publish_frequency 20 Hz (sim): the arm links' tf for RViz and the few lookups of a camera on
       an arm at rest (Eye) or at a cloud's stamp (interpolated); every rospy tf listener of the lab
       (the members, the driver) deserialises each /tf message, 3-5 % of a core at 100-300 a wall
       second. The arm watchers read joint_states (50 Hz), not tf. -->
  <group ns="dummy">
    <param name="robot_description" command="python3 -m youbot_lab_description.urdf dummy"/>
    <node name="robot_state_publisher" pkg="robot_state_publisher" type="robot_state_publisher">
      <param name="publish_frequency" value="20.0"/>
    </node>
  </group>
  <group ns="rose">
    <param name="robot_description" command="python3 -m youbot_lab_description.urdf rose"/>
    <node name="robot_state_publisher" pkg="robot_state_publisher" type="robot_state_publisher">
      <param name="publish_frequency" value="20.0"/>
    </node>
  </group>

  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" output="screen" args="-d $(arg rviz_config)"/>
</launch>
