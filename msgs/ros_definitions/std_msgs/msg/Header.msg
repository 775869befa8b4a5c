# Stamp and coordinate frame of stamped data.
builtin_interfaces/Time stamp
string frame_id
