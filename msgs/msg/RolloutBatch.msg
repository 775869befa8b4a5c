# Experience from one rollout worker (distributed training; docs/ARCHITECTURE.md). Published on
# /training/rollouts, reliable, keep-all. PPO: one rollout of `steps` steps made with policy
# `policy_version`; SAC: a stretch of transitions made with the newest policy the worker had.
# Arrays are row-major: index (t * num_envs + j) * width for step t of the batch's environment j.

# The worker's name (its ROS node name).
string worker

# Version of the PolicyWeights the actions came from.
uint64 policy_version

# Global index of the batch's first environment (environment j is first_env + j).
uint32 first_env

# Environments in the batch, time steps per environment, observation and action lengths (count).
uint32 num_envs
uint32 steps
uint32 obs_dim
uint32 action_dim

# Finished episodes of each environment after the batch (its next episode's seed follows from it).
uint64[] episode_counts

# Observation before each action, as the environment gave it (not normalised).
float32[] observations

# Each action as sampled (PPO: before clipping to [-1, 1], as the update needs it).
float32[] actions

# Reward of each step (unscaled), and how the step ended its episode.
float32[] rewards
bool[] terminated
bool[] truncated

# Simulated time since the episode's reset (s) and coverage so far (percent; 0 for tasks without).
float64[] time_s
float64[] coverage_pct

# PPO only (empty for SAC): log-probability of each action and the critic's value of its observation.
float32[] log_probs
float32[] values

# Steps (t * num_envs + j) that ended an episode, the episode's last observation for each, and
# (PPO) the critic's value of it for a truncated episode (0 for a terminated one).
uint32[] final_index
float32[] final_observations
float32[] final_values

# Observation of each environment after the batch's last step (PPO bootstraps from it).
float32[] next_observations
