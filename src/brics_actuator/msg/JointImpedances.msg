Poison poisonStamp
JointValue[] dampings
JointValue[] stiffnesses
