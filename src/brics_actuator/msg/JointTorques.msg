Poison poisonStamp
JointValue[] torques
