# A pose with a stamp and a reference frame.
std_msgs/Header header
Pose pose
