<launch>
  <!-- The arm members (rats_youbot): dummy (table arm) and rose (the arm on the mobile base).
       Include from launch/lab.launch; they talk only to the driver topics in /dummy and /rose. -->
  <arg name="dummy" default="true" doc="start the dummy member (robot namespace /dummy)"/>
  <arg name="rose" default="true" doc="start the rose member (robot namespace /rose)"/>
  <arg name="inactivity_timeout" default="60.0" doc="s without goals before the arm goes to its safe state (0 = never)"/>
  <arg name="correct_droop" default="true"
       doc="when the arm stalls within 0.05 rad of the target, re-send target + remaining error (lab_sim's j2/j4 sag ~0.014 rad under gravity); false = re-send the same command (thesis)"/>
  <node if="$(arg dummy)" name="dummy" pkg="rats_youbot" type="dummy" output="screen">
    <param name="robot" value="dummy"/>
    <param name="inactivity_timeout" value="$(arg inactivity_timeout)"/>
    <param name="correct_droop" value="$(arg correct_droop)"/>
  </node>
  <node if="$(arg rose)" name="rose" pkg="rats_youbot" type="rose" output="screen">
    <param name="robot" value="rose"/>
    <param name="inactivity_timeout" value="$(arg inactivity_timeout)"/>
    <param name="correct_droop" value="$(arg correct_droop)"/>
  </node>
</launch>
