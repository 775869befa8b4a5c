# Pose in header.frame_id and twist in child_frame_id of a moving body.
std_msgs/Header header
string child_frame_id
geometry_msgs/PoseWithCovariance pose
geometry_msgs/TwistWithCovariance twist
