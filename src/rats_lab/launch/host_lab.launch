<launch>
  <!-- The lab PC of a multi-host setup (SPEC §10 "Several hosts", issue 12): the ROS master (via
       roslaunch), the simulator, rats_core and the wall camera's member hawk. Start it first, then
       host_rose.launch on Rose's PC and host_dummy.launch on Dummy's, each with the same
       ROS_MASTER_URI and its own ROS_IP:
         ROS_MASTER_URI=http://<lab ip>:11311 ROS_IP=<lab ip> roslaunch rats_lab host_lab.launch
       roslaunch itself finds the master through the environment; ros_ip/master_uri set it for the
       nodes. On real robots set sim:=false and run the youBot drivers on the robots' PCs. -->
  <arg name="ros_ip" default="$(optenv ROS_IP 127.0.0.1)" doc="this host's address, advertised by its nodes (ROS_IP)"/>
  <arg name="master_uri" default="$(optenv ROS_MASTER_URI http://127.0.0.1:11311)" doc="the master (ROS_MASTER_URI)"/>
  <arg name="sim" default="true" doc="run lab_sim and the robot state publishers on this host"/>
  <arg name="sim_time" default="$(arg sim)" doc="the nodes run on the simulator's /clock (/use_sim_time): true with a simulator, here or on another host (sim:=false sim_time:=true); false on real robots"/>
  <arg name="core" default="true" doc="run rats_core on this host"/>
  <arg name="hawk" default="true" doc="run the hawk member on this host"/>
  <arg name="seed" default="0" doc="seed of lab_sim's noise and random spawns"/>
  <arg name="noise" default="true" doc="simulation noise on (true) or exact (false)"/>
  <arg name="real_time_factor" default="1.0" doc="1 = real time, X = X times real time, 0 = as fast as possible"/>
  <arg name="object_x" default="nan" doc="object spawn x in map [m]; nan = lab.yaml's spawn (with sim)"/>
  <arg name="object_y" default="nan" doc="object spawn y in map [m]; nan = lab.yaml's spawn"/>
  <arg name="object_yaw" default="nan" doc="object spawn yaw in map [rad]; nan = lab.yaml's"/>
  <arg name="rose_x" default="nan" doc="Rose's start x in map [m] in the simulator (with rose_y, rose_yaw); give host_rose.launch the same; nan = lab.yaml's"/>
  <arg name="rose_y" default="nan" doc="Rose's start y in map [m]; nan = lab.yaml's"/>
  <arg name="rose_yaw" default="nan" doc="Rose's start yaw in map [rad]; nan = lab.yaml's"/>
  <arg name="memory_file" default="" doc="global memory file; '' = $ROS_HOME/rats/memory.json"/>
  <arg name="lost_after" default="" doc="s wall time: a silent member is lost; a task using it aborts ('' = rats config/rats_core.yaml's, 5 s)"/>
  <arg name="receiver_grasp" default="aimed"
       doc="where the handover's receiver grasps (rats_core ~handover/receiver_grasp): aimed (the middle of the object's free part, the grasp checked before the giver opens, one regrasp) | thesis (T_tau, holding only)"/>
  <arg name="negotiation" default="ours" doc="handover-point negotiation: ours (step from the reach shortfall) | thesis (halve, back off 10 %)"/>
  <env name="ROS_IP" value="$(arg ros_ip)"/>
  <env name="ROS_MASTER_URI" value="$(arg master_uri)"/>
  <!-- before any node starts: a node reads /use_sim_time once, at init (Hawk on wall time would
       wait for a cloud stamped after the wall clock, i.e. for ever) -->
  <param name="/use_sim_time" value="$(arg sim_time)"/>

  <include if="$(arg sim)" file="$(find lab_sim)/launch/sim.launch">
    <arg name="seed" value="$(arg seed)"/>
    <arg name="noise" value="$(arg noise)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="object_x" value="$(arg object_x)"/>
    <arg name="object_y" value="$(arg object_y)"/>
    <arg name="object_yaw" value="$(arg object_yaw)"/>
    <arg name="rose_x" value="$(arg rose_x)"/>
    <arg name="rose_y" value="$(arg rose_y)"/>
    <arg name="rose_yaw" value="$(arg rose_yaw)"/>
  </include>
  <include if="$(arg core)" file="$(find rats)/launch/core.launch">
    <arg name="memory_file" value="$(arg memory_file)"/>
    <arg name="lost_after" value="$(arg lost_after)"/>
    <arg name="handover_module" value="rats_youbot.handover_core"/>
  </include>
  <!-- the handover step's ~handover/<key> (declared in rats_youbot; the memory's handover/config overrides them) -->
  <rosparam if="$(arg core)" command="load" file="$(find rats_youbot)/config/handover.yaml" ns="rats_core"/>
  <param if="$(arg core)" name="rats_core/handover/negotiation" value="$(arg negotiation)"/>
  <param if="$(arg core)" name="rats_core/handover/receiver_grasp" value="$(arg receiver_grasp)"/>
  <include if="$(arg hawk)" file="$(find rats_perception)/launch/perception.launch">
    <arg name="hawk" value="true"/>
    <arg name="eye" value="false"/>
  </include>
</launch>
