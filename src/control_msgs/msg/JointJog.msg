# Jog some joints (names are case-sensitive, any subset of the robot's).
Header header
string[] joint_names
float64[] displacements  # m or rad, in joint_names' order
float64[] velocities     # m/s or rad/s, in joint_names' order
float64 duration
