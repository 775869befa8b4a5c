# Camera coverage of the stomach wall after one control step (docs/ARCHITECTURE.md, "Coverage").
# A mesh vertex counts as seen once it has been within the camera's range and field of view
# with nothing in between; seen vertices stay seen until the episode ends.

# stamp: simulation time at the end of the control step; frame_id: the world frame.
std_msgs/Header header

# Fraction of the stomach's vertices seen so far this episode, seen / total.
# Dimensionless, in [0, 1]; coverage in percent is 100 * ratio.
float64 ratio

# Number of vertices seen so far this episode (count).
uint32 seen

# Number of vertices of the stomach mesh (count).
uint32 total

# Increase of ratio during this control step (dimensionless fraction, >= 0);
# the reward's delta C in percentage points is 100 * step_gain.
float64 step_gain
