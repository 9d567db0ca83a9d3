<launch>
  <!-- The arm members (rats_youbot): dummy (table arm) and rose (the arm on the mobile base),
       and the signal light that announces their motions (SPEC §10).
       Include from rats_lab/launch/lab.launch; they talk only to the driver topics in /dummy and /rose. -->
  <arg name="dummy" default="true" doc="start the dummy member (robot namespace /dummy)"/>
  <arg name="rose" default="true" doc="start the rose member (robot namespace /rose)"/>
  <arg name="inactivity_timeout" default="60.0" doc="s without goals before the arm goes to its safe state (0 = never)"/>
  <arg name="localization" default="fused" doc="Rose's localization (rose ~localizer): fused (EKF of odometry + laser wall lines) | thesis (thesis 6.5: the target as the new pose, then the laser value of the wall line odometry chooses; with it the thesis' open-loop drive, one per move)"/>
  <arg name="pipeline" default="ours" doc="Rose's pickup (rose ~pipeline): ours | thesis (thesis 6.4.1 / 7: Eye corrections up to 10, a missed grasp fails at once)"/>
  <arg name="initial_pose" default="" doc="Rose's start pose [x, y, yaw] in map (m, rad) where her odometry starts; '' = config/lab_map.yaml's rose/start"/>
  <arg name="calibration" default="$(find rats_youbot)/config/rose_calibration.yaml"
       doc="Rose's localization calibration (rosrun rats_lab calibrate_rose writes it): the laser's noise and the start pose's sigma into ~localization/"/>
  <arg name="base_guard" default="true" doc="start base_guard: zero velocity on /rose/cmd_vel when rose's heartbeat stops for 1 s while the base moves"/>
  <arg name="signal_light" default="true" doc="start the signal_light member (/signal_light/state: green | yellow | red)"/>
  <arg name="require_light" default="true"
       doc="every arm and gripper motion waits for the signal light's warn (5 s yellow blink when idle); false = move without it"/>
  <node if="$(arg signal_light)" name="signal_light" pkg="rats_youbot" type="signal_light" output="screen">
    <rosparam command="load" file="$(find rats_youbot)/config/signal_light.yaml"/>
  </node>
  <node if="$(arg dummy)" name="dummy" pkg="rats_youbot" type="dummy" output="screen">
    <rosparam command="load" file="$(find rats_youbot)/config/dummy.yaml"/>
    <param name="inactivity_timeout" value="$(arg inactivity_timeout)"/>
    <param name="require_light" value="$(arg require_light)"/>
  </node>
  <node if="$(arg rose)" name="rose" pkg="rats_youbot" type="rose" output="screen">
    <!-- her own parameters, and of the shared ones: robot, the Eye for pickup, the floor for place, the
         heartbeat base_guard watches; then the calibration over ~localization/ -->
    <rosparam command="load" file="$(find rats_youbot)/config/rose.yaml"/>
    <rosparam command="load" file="$(arg calibration)"/>
    <param name="inactivity_timeout" value="$(arg inactivity_timeout)"/>
    <param name="require_light" value="$(arg require_light)"/>
    <param name="localizer" value="$(arg localization)"/>
    <param name="pipeline" value="$(arg pipeline)"/>
    <param name="map_file" value="$(find rats_youbot)/config/lab_map.yaml"/>
    <rosparam if="$(eval initial_pose != '')" param="initial_pose" subst_value="true">$(arg initial_pose)</rosparam>
  </node>
  <!-- Rose's host, beside the driver (SPEC §10) -->
  <node if="$(arg base_guard)" name="base_guard" pkg="rats_youbot" type="base_guard" output="screen">
    <rosparam command="load" file="$(find rats_youbot)/config/base_guard.yaml"/>
  </node>
</launch>
