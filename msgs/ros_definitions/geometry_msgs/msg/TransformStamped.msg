# The transform from header.frame_id to child_frame_id.
std_msgs/Header header
string child_frame_id
Transform transform
