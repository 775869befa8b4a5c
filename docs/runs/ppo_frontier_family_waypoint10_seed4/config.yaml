# configs/capsule_ppo_frontier_family_waypoint5_seed4.yaml with a decision every 10 control steps (1 s, about
# the time the capsule trails the magnet when dragged) instead of 5. The same control steps and updates as the
# 5-step runs: 250k decisions (2.5M control steps), buffer 2048 (64 decisions per environment per update), gamma
# 0.96 per decision (≈ 0.996 per control step), time horizon 256.
#   magscan train --env capsule --observation frontier --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_frontier_family_waypoint10_seed4.yaml --out R
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 256
      buffer_size: 2048
      learning_rate: 1.0e-3
      learning_rate_schedule: linear
      beta: 5.0e-3
      epsilon: 0.2
      lambd: 0.95
      num_epoch: 5
      fused_learner: true
    network_settings:
      hidden_units: 128
      num_layers: 2
      normalize: true
      activation: swish
    reward_signals:
      extrinsic:
        gamma: 0.96
        strength: 1.0
    max_steps: 250000
    time_horizon: 256
    summary_freq: 4096
    checkpoint_interval: 25000
env_settings:
  num_envs: 32
  seed: 4
  num_threads: 2
  waypoint_hold_steps: 10
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, builtin, builtin, builtin, builtin, builtin, builtin, "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*"]
