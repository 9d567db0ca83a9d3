<launch>
  <!-- Dummy's PC in a multi-host setup (issue 12): the dummy member (table arm) and the signal
       light. Start after host_lab.launch, with ROS_MASTER_URI pointing at the lab PC:
         ROS_MASTER_URI=http://<lab ip>:11311 ROS_IP=<dummy ip> roslaunch rats_lab host_dummy.launch -->
  <arg name="ros_ip" default="$(optenv ROS_IP 127.0.0.1)" doc="this host's address, advertised by its nodes (ROS_IP)"/>
  <arg name="master_uri" default="$(optenv ROS_MASTER_URI http://127.0.0.1:11311)" doc="the master (ROS_MASTER_URI)"/>
  <arg name="inactivity_timeout" default="60.0" doc="s without goals before the arm goes to its safe state (0 = never)"/>
  <env name="ROS_IP" value="$(arg ros_ip)"/>
  <arg name="sim_time" default="" doc="true: the nodes run on a simulator's /clock (/use_sim_time, set here before they start, so this host need not wait for the lab host's); '' = leave /use_sim_time as the lab host set it"/>
  <env name="ROS_MASTER_URI" value="$(arg master_uri)"/>
  <param if="$(eval sim_time != '')" name="/use_sim_time" value="$(arg sim_time)"/>

  <include file="$(find rats_youbot)/launch/youbot.launch">
    <arg name="dummy" value="true"/>
    <arg name="rose" value="false"/>
    <arg name="inactivity_timeout" value="$(arg inactivity_timeout)"/>
    <arg name="base_guard" value="false"/>
  </include>
</launch>
