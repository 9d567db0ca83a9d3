<launch>
  <!-- The camera members: hawk (wall camera, find_obj) and eye (Rose's gripper camera,
       find_obj_near). Include from rats_lab/launch/lab.launch; they run without a core too (then memory
       calls fail with a clear error, pass the object inline). Their parameters: config/hawk.yaml and
       config/eye.yaml (units there), then the args below. -->
  <arg name="hawk" default="true" doc="start the hawk member"/>
  <arg name="eye" default="true" doc="start the eye member"/>
  <arg name="hawk_calibration" default="$(find rats_perception)/config/hawk_calibration.yaml"
       doc="Hawk's bias correction (calibrate_hawk writes it); '' = the package default"/>
  <arg name="use_calibration" default="true" doc="apply Hawk's bias correction"/>
  <arg name="hawk_correction" default="" doc="Hawk's correction model (~correction): tps | thesis | quadratic | none; '' = rats_perception.hawk_correction.DEFAULT_MODEL"/>

  <node if="$(arg hawk)" name="hawk" pkg="rats_perception" type="hawk" output="screen">
    <rosparam command="load" file="$(find rats_perception)/config/hawk.yaml"/>
    <param name="calibration_file" value="$(arg hawk_calibration)"/>
    <param name="use_calibration" value="$(arg use_calibration)"/>
    <param if="$(eval hawk_correction != '')" name="correction" value="$(arg hawk_correction)"/>
  </node>
  <node if="$(arg eye)" name="eye" pkg="rats_perception" type="eye" output="screen">
    <rosparam command="load" file="$(find rats_perception)/config/eye.yaml"/>
  </node>
</launch>
