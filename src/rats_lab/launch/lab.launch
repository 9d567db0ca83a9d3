<launch>
  <!-- The whole lab (SPEC §3): master via roslaunch, simulator, robot state publishers, the
       RATS core and every member; RViz and its marker helper with rviz:=true. -->
  <arg name="gui" default="false" doc="open the pybullet GUI (needs a display); false = pybullet DIRECT"/>
  <arg name="rviz" default="false" doc="start RViz with lab_sim's config (robots, tf, clouds, scan, Rose's estimated and true pose, the light, the handover point) and the marker helper"/>
  <arg name="seed" default="0" doc="seed of every noise generator and of the object's random spawn"/>
  <arg name="noise" default="true" doc="simulation noise on (true) or exact (false)"/>
  <arg name="real_time_factor" default="1.0" doc="1 = real time, X = X times real time, 0 = as fast as possible"/>
  <arg name="object_x" default="nan" doc="object spawn x in map [m]; nan = lab.yaml's spawn"/>
  <arg name="object_y" default="nan" doc="object spawn y in map [m]; nan = lab.yaml's spawn"/>
  <arg name="object_yaw" default="nan" doc="object spawn yaw in map [rad] (with object_x/object_y); nan = lab.yaml's"/>
  <arg name="rose_x" default="nan" doc="Rose's start x in map [m]; with rose_y and rose_yaw (all three or none): lab_sim's start pose and Rose's ~initial_pose; nan = lab.yaml's"/>
  <arg name="rose_y" default="nan" doc="Rose's start y in map [m]; nan = lab.yaml's"/>
  <arg name="rose_yaw" default="nan" doc="Rose's start yaw in map [rad]; nan = lab.yaml's"/>
  <!-- the thesis' pipeline beside ours in the same simulator (SPEC §9): pipeline:=thesis sets the
       defaults of the three choices below; each can still be given on its own -->
  <arg name="pipeline" default="ours" doc="ours | thesis: the defaults of localization (with it the base's drive), negotiation and hawk_correction (thesis = the thesis' choice for all three), and Rose's pickup"/>
  <arg name="localization" default="$(eval {'ours': 'fused', 'thesis': 'thesis'}[arg('pipeline')])"
       doc="Rose's localization (rose ~localizer): fused (EKF of odometry + laser wall lines) | thesis (thesis 6.5: the target as the new pose, then the laser value of the wall line odometry chooses; with it the thesis' open-loop drive)"/>
  <arg name="hawk_correction" default="$(eval {'ours': '', 'thesis': 'thesis'}[arg('pipeline')])"
       doc="Hawk's bias correction model (hawk ~correction): tps | thesis (per-direction linear factors) | quadratic | none; '' = rats_perception's default"/>

  <!-- the simulator (replace by the real drivers on hardware) -->
  <include file="$(find lab_sim)/launch/sim.launch">
    <arg name="gui" value="$(arg gui)"/>
    <arg name="rviz" value="$(arg rviz)"/>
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

  <!-- RATS: the core (registry, global memory, task files) and every member: the cameras hawk
       and eye (rats_perception), the arms dummy and rose, Rose's base_guard and the signal light
       (rats_youbot). -->
  <arg name="core" default="true" doc="start rats_core (coordinator and global memory)"/>
  <arg name="memory_file" default="" doc="global memory file; '' = $ROS_HOME/rats/memory.json"/>
  <arg name="members" default="true" doc="start the RATS members (hawk, eye)"/>
  <arg name="receiver_grasp" default="$(eval {'ours': 'aimed', 'thesis': 'thesis'}[arg('pipeline')])"
       doc="where the handover's receiver grasps (rats_core ~handover/receiver_grasp): aimed (the middle of the object's free part, the grasp checked before the giver opens, one regrasp) | thesis (T_tau, holding only)"/>
  <arg name="negotiation" default="$(eval {'ours': 'ours', 'thesis': 'thesis'}[arg('pipeline')])"
       doc="handover-point negotiation (rats_core ~handover/negotiation): ours (step from the reach shortfall) | thesis (halve, back off 10 %)"/>
  <include if="$(arg core)" file="$(find rats)/launch/core.launch">
    <arg name="memory_file" value="$(arg memory_file)"/>
    <arg name="handover_module" value="rats_youbot.handover_core"/>
  </include>
  <!-- the handover step's ~handover/<key> (declared in rats_youbot; the memory's handover/config overrides them) -->
  <rosparam if="$(arg core)" command="load" file="$(find rats_youbot)/config/handover.yaml" ns="rats_core"/>
  <param if="$(arg core)" name="rats_core/handover/negotiation" value="$(arg negotiation)"/>
  <param if="$(arg core)" name="rats_core/handover/receiver_grasp" value="$(arg receiver_grasp)"/>
  <include if="$(arg members)" file="$(find rats_perception)/launch/perception.launch">
    <arg name="hawk_correction" value="$(arg hawk_correction)"/>
  </include>
  <arg name="youbot_members" default="true" doc="start the arm members dummy and rose, base_guard and the signal light (rats_youbot; the actions: rats_youbot/README.md)"/>
  <include if="$(arg youbot_members)" file="$(find rats_youbot)/launch/youbot.launch">
    <arg name="localization" value="$(arg localization)"/>
    <arg name="pipeline" value="$(arg pipeline)"/>
    <arg name="initial_pose" value="$(eval '' if arg('rose_x') == 'nan' else '[%s, %s, %s]' % (arg('rose_x'), arg('rose_y'), arg('rose_yaw')))"/>
  </include>

  <!-- a rosbag of the run, to watch it again in RViz with lab_sim's config (rats_lab/README.md).
       Recorded: tf, tf_static, joint states, odometry, /rose/scan, Rose's estimated and true pose, the
       object's true pose, the markers, the signal light, every /rats topic and /rosout_agg. Not
       recorded: the point clouds and images (a 640x480 cloud is ~10 MB a frame, and lab_sim renders a
       camera only while someone subscribes: recording them would cost 25 ms a frame of the run's own
       CPU and change its timing) and /clock (rosbag play clock:=true makes it from the bag).
       Bounded: lz4, split at 100 MB, the last 3 parts kept. -->
  <arg name="record" default="false" doc="record the run's rosbag (the topics above; lz4, at most 3 x 100 MB) into bag_dir"/>
  <arg name="bag_dir" default="." doc="directory for the bag (must exist; relative = to ROS_HOME); file lab_&lt;date&gt;.bag"/>
  <arg name="record_topics" default="/tf|/tf_static|/(rose|dummy)/joint_states|/rose/base/joint_states|/rose/odom|/rose/scan|/rose/pose|/lab_sim/ground_truth/(rose|object)|/signal_light/.*|/rats/.*|/[^/]+/rats/.*|.*marker.*|/rosout_agg"
       doc="regular expression of the topics recorded (rosbag record -e)"/>
  <node if="$(arg record)" name="record" pkg="rosbag" type="record"
        args="-o $(arg bag_dir)/lab --lz4 --split --size=100 --max-splits=3 -e '$(arg record_topics)' -x '.*(points|image|depth|camera_info).*'"/>

  <!-- RViz helpers: the signal light's state as a marker (RViz has no display for a string) -->
  <node if="$(arg rviz)" name="lab_markers" pkg="rats_lab" type="lab_markers">
    <rosparam command="load" file="$(find rats_lab)/config/lab_markers.yaml"/>
  </node>
</launch>
