# A span of time: seconds plus nanoseconds in [0, 1e9).
int32 sec
uint32 nanosec
