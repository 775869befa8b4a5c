# The learner's policy for its rollout workers (distributed training; docs/ARCHITECTURE.md,
# "Training across machines"). Published on /training/policy_weights, reliable + transient local,
# depth 1: a worker that joins late, or a learner that restarts, hands out the newest one.

# Number of updates the learner had made when it published this policy (0 before the first).
uint64 version

# Environment steps the learner had consumed by then (count).
uint64 step

# A magscan checkpoint (safetensors, format magscan-policy/1) with what a worker acts with: the
# actor, the observation normaliser and the behaviour config; for PPO also the critic and the
# sampling RNG's position (synchronous PPO replays the learner's exploration noise exactly).
# Empty in the learner's last message: training is over and the workers stop.
uint8[] checkpoint
