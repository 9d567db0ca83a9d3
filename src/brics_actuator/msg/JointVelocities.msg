Poison poisonStamp
JointValue[] velocities
