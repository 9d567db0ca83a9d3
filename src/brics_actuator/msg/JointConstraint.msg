#smaller, greater, equal or <, >, =
string type
JointValue value
