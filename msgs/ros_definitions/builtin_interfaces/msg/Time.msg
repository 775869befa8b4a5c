# A point in time: seconds and nanoseconds since the clock's epoch (magscan: simulation time).
int32 sec
uint32 nanosec
