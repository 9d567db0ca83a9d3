<launch>
  <!-- Rose's PC in a multi-host setup (issue 12): the rose member (arm; base when it has one), the
       gripper camera's member eye and whatever rats_youbot runs beside Rose's driver (base_guard).
       Start after host_lab.launch, with ROS_MASTER_URI pointing at the lab PC:
         ROS_MASTER_URI=http://<lab ip>:11311 ROS_IP=<rose ip> roslaunch rats_lab host_rose.launch -->
  <arg name="ros_ip" default="$(optenv ROS_IP 127.0.0.1)" doc="this host's address, advertised by its nodes (ROS_IP)"/>
  <arg name="master_uri" default="$(optenv ROS_MASTER_URI http://127.0.0.1:11311)" doc="the master (ROS_MASTER_URI)"/>
  <arg name="inactivity_timeout" default="60.0" doc="s without goals before the arm goes to its safe state (0 = never)"/>
  <arg name="rose_x" default="nan" doc="Rose's start x in map [m], where her odometry starts (with rose_y and rose_yaw, all three or none; the simulator's host_lab.launch takes the same); nan = rats_youbot's lab_map.yaml rose/start"/>
  <arg name="rose_y" default="nan" doc="Rose's start y in map [m]; nan = lab_map.yaml's"/>
  <arg name="rose_yaw" default="nan" doc="Rose's start yaw in map [rad]; nan = lab_map.yaml's"/>
  <env name="ROS_IP" value="$(arg ros_ip)"/>
  <arg name="sim_time" default="" doc="true: the nodes run on a simulator's /clock (/use_sim_time, set here before they start, so this host need not wait for the lab host's); '' = leave /use_sim_time as the lab host set it"/>
  <env name="ROS_MASTER_URI" value="$(arg master_uri)"/>
  <param if="$(eval sim_time != '')" name="/use_sim_time" value="$(arg sim_time)"/>

  <include file="$(find rats_youbot)/launch/youbot.launch">
    <arg name="dummy" value="false"/>
    <arg name="rose" value="true"/>
    <arg name="signal_light" value="false"/>   <!-- one light in the lab: host_dummy.launch starts it -->
    <arg name="inactivity_timeout" value="$(arg inactivity_timeout)"/>
    <arg name="base_guard" value="true"/>
    <arg name="initial_pose" value="$(eval '' if arg('rose_x') == 'nan' else '[%s, %s, %s]' % (arg('rose_x'), arg('rose_y'), arg('rose_yaw')))"/>
  </include>
  <include file="$(find rats_perception)/launch/perception.launch">
    <arg name="hawk" value="false"/>
    <arg name="eye" value="true"/>
  </include>
</launch>
