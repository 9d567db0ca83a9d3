# nodes/lab_markers (lab.launch rviz:=true; defaults and types: rats_lab.markers.MARKER_DEFAULTS):
# where RViz shows the signal light.
light_frame: dummy/arm_link_0      # (frame) of light_position
light_position: [0.0, 0.0, 0.7]    # m, the sphere's centre in light_frame (above Dummy's arm)
light_diameter: 0.08               # m, the sphere's diameter
