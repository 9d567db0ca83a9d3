Poison poisonStamp
JointValue[] positions
