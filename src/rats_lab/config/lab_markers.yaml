# nodes/lab_markers (lab.launch rviz:=true): every ~param it reads, default and unit - where RViz
# shows the signal light (the declaration: rats_lab.markers.MARKER_DEFAULTS is read from this file).
light_frame: dummy/arm_link_0      # (frame) of light_position
light_position: [0.0, 0.0, 0.7]    # m, the sphere's centre in light_frame (above Dummy's arm)
light_diameter: 0.08               # m, the sphere's diameter
