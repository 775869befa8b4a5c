# A compressed image (format names the encoding, e.g. "png" or "jpeg").
std_msgs/Header header
string format
uint8[] data
