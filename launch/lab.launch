<launch>
  <!-- The whole lab (SPEC §3): master via roslaunch, simulator, robot state publishers, and
       (later) the RATS core and every member. -->
  <arg name="gui" default="false" doc="open the pybullet GUI (needs a display); false = pybullet DIRECT"/>
  <arg name="rviz" default="false" doc="start RViz with lab_sim's config"/>
  <arg name="seed" default="0" doc="seed of every noise generator and of the object's random spawn"/>
  <arg name="noise" default="true" doc="simulation noise on (true) or exact (false)"/>
  <arg name="real_time_factor" default="1.0" doc="1 = real time, X = X times real time, 0 = as fast as possible"/>
  <arg name="object_x" default="nan" doc="object spawn x in map [m]; nan = lab.yaml's spawn"/>
  <arg name="object_y" default="nan" doc="object spawn y in map [m]; nan = lab.yaml's spawn"/>

  <!-- the simulator (replace by the real drivers on hardware) -->
  <include file="$(find lab_sim)/launch/sim.launch" pass_all_args="true"/>

  <!-- ===== RATS core and members go here (issues for rats, rats_perception, rats_youbot) =====
       e.g. <node name="rats_core" pkg="rats" type="rats_core" output="screen"/>
            <node name="hawk" pkg="rats_perception" type="hawk" output="screen"/>
            <node name="eye" pkg="rats_perception" type="eye" output="screen"/>
            <node name="dummy" pkg="rats_youbot" type="dummy" output="screen"/>
            <node name="rose" pkg="rats_youbot" type="rose" output="screen"/>
            <node name="signal_light" pkg="rats" type="signal_light" output="screen"/>
       ========================================================================================= -->
</launch>
