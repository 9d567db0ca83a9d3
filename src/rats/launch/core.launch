<launch>
  <!-- RATSCore alone (SPEC §4): registry, global memory, task files, contract net. Its parameters:
       config/rats_core.yaml (units there), then the args below. -->
  <arg name="memory_file" default=""
       doc="where the global memory is persisted, atomically on every acknowledged write ('' = $ROS_HOME/rats/memory.json)"/>
  <arg name="lost_after" default="" doc="s wall time: a silent member is lost; a task using it aborts ('' = config/rats_core.yaml's, 5 s)"/>
  <arg name="handover_module" default="" doc="Python module that registers the handover core task (rats.handover.set_handover)"/>
  <node name="rats_core" pkg="rats" type="rats_core" output="screen" required="false">
    <rosparam command="load" file="$(find rats)/config/rats_core.yaml"/>
    <param name="memory_file" value="$(arg memory_file)"/>
    <param if="$(eval lost_after != '')" name="lost_after" value="$(arg lost_after)"/>
    <param name="handover_module" value="$(arg handover_module)"/>
  </node>
</launch>
