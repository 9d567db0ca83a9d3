time timeStamp
Poison poisonStamp
string base_frame_uri
string target_frame_uri
# need some more frames?
CartesianVector translation
CartesianVector rotation
