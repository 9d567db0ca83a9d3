<launch>
  <!-- Watch a recorded run again (lab.launch record:=true, bench/system_test.py with bags kept): a master,
       sim time from the bag, the two robots' descriptions (RViz's RobotModel reads them), the
       signal light's marker from its recorded state, RViz with lab_sim's config, and the bag. No
       simulator and no RATS node: everything shown comes from the bag. -->
  <arg name="bag" doc="the bag file (e.g. test_results/system_test/bags/thesis_run03_lab10002.bag)"/>
  <arg name="rate" default="1.0" doc="playback speed (rosbag play -r)"/>
  <arg name="start" default="0.0" doc="s into the bag to start at (rosbag play -s)"/>
  <arg name="rviz_config" default="$(find lab_sim)/rviz/lab.rviz" doc="RViz config (lab_sim's)"/>

  <param name="/use_sim_time" value="true"/>
  <param name="dummy/robot_description" command="python3 -m youbot_lab_description.urdf dummy"/>
  <param name="rose/robot_description" command="python3 -m youbot_lab_description.urdf rose"/>
  <node name="lab_markers" pkg="rats_lab" type="lab_markers">
    <rosparam command="load" file="$(find rats_lab)/config/lab_markers.yaml"/>
  </node>
  <node name="rviz" pkg="rviz" type="rviz" args="-d $(arg rviz_config)"/>
  <node name="play" pkg="rosbag" type="play" required="true" output="screen"
        args="--clock -r $(arg rate) -s $(arg start) $(arg bag)"/>
</launch>
