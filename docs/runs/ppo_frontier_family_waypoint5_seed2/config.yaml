# configs/capsule_ppo_relative_family_waypoint5_seed2.yaml (waypoint actions every 5 control steps), trained on
# the frontier observation (the relative set plus where the unseen wall is: the unseen centroid and the nearest
# region with unseen wall, relative to the capsule over the half-extent). With waypoint actions "go to the
# nearest unseen region" is nearly a copy of one observation into the action. The same trainer config; only
# the command's --observation differs:
#   magscan train --env capsule --observation frontier --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_frontier_family_waypoint5_seed2.yaml --out R
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 256
      buffer_size: 4096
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
        gamma: 0.98
        strength: 1.0
    max_steps: 500000
    time_horizon: 512
    summary_freq: 8192
    checkpoint_interval: 50000
env_settings:
  num_envs: 32
  seed: 2
  num_threads: 2
  waypoint_hold_steps: 5
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, builtin, builtin, builtin, builtin, builtin, builtin, "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*"]
