# A mesh file embedded in a message.
string filename
uint8[] data
