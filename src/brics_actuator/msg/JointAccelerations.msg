Poison poisonStamp
JointValue[] accelerations
