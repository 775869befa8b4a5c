# Start and end of one scanning episode (docs/ARCHITECTURE.md). Published on /episode with
# transient-local durability when an episode starts and again when it ends.

# stamp: simulation time of publication; frame_id: empty.
std_msgs/Header header

# Episode number, counting from 0 since the simulator started (count).
uint32 index

# Seed the world was reset with for this episode.
uint64 seed

# Simulation time at which the episode started (s, ns).
builtin_interfaces/Time start

# Simulation time at which the episode ended (s, ns); zero while the episode is running.
builtin_interfaces/Time end

# Why the episode ended: "" while running, "time_limit" after the configured number of steps,
# "capsule_speed", "capsule_bounds" or "magnet_bounds" when a safety bound was left,
# "shutdown" when the simulator stopped.
string reason
