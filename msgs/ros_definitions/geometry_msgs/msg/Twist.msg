# Velocity: linear (m/s) and angular (rad/s).
Vector3 linear
Vector3 angular
