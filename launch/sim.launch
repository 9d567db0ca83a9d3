<launch>
  <!-- The simulator alone (SPEC §3): lab_sim + robot_state_publishers. -->
  <arg name="gui" default="false" doc="open the pybullet GUI (needs a display); false = pybullet DIRECT"/>
  <arg name="rviz" default="false" doc="start RViz with lab_sim's config"/>
  <arg name="seed" default="0" doc="seed of every noise generator and of the object's random spawn"/>
  <arg name="noise" default="true" doc="simulation noise on (true) or exact (false)"/>
  <arg name="real_time_factor" default="1.0" doc="1 = real time, X = X times real time, 0 = as fast as possible"/>
  <arg name="object_x" default="nan" doc="object spawn x in map [m]; nan = lab.yaml's spawn"/>
  <arg name="object_y" default="nan" doc="object spawn y in map [m]; nan = lab.yaml's spawn"/>

  <include file="$(find lab_sim)/launch/sim.launch" pass_all_args="true"/>
</launch>
