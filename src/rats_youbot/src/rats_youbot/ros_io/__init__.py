"""The ROS side of rats_youbot (rospy, tf2; create after init_node). The members themselves
(:mod:`rats_youbot.member`, :mod:`rats_youbot.rose`, :mod:`rats_youbot.light`) know no ROS: each
node builds its member with a ``start`` callable from here, which its ``on_start`` runs once the
node is up: it reads the node's ~params (declared in the package's config/, :func:`ros_helpers.params.load_params`)
and wires the driver topics, the clock and tf.

* :mod:`~rats_youbot.ros_io.clock` — the motion clock on rospy time, topic names in a robot's namespace.
* :mod:`~rats_youbot.ros_io.arm` — an arm member's ~params, :class:`~rats_youbot.ros_io.arm.RosArmIO`, ``start_arm``.
* :mod:`~rats_youbot.ros_io.base` — Rose's base ~params, :class:`~rats_youbot.ros_io.base.RosBaseIO`, ``start_rose``.
* :mod:`~rats_youbot.ros_io.light` — the signal light's ~params, :class:`~rats_youbot.ros_io.light.RosLightIO`, ``start_light``.
* :mod:`~rats_youbot.ros_io.handover` — the core's ``~handover/<key>`` params and rosconsole for the handover step.
* :mod:`~rats_youbot.ros_io.nodes` — the mains of nodes/dummy, nodes/rose and nodes/signal_light.
"""
