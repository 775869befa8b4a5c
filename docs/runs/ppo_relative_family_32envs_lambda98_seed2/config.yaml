# configs/capsule_ppo_relative_family_rr_p12_32envs.yaml (the shipped generalist's config) with GAE's lambda
# 0.95 -> 0.98, seed 2: stop 32's test of whether a longer credit assignment (the end caps pay off seconds after
# the turn towards them) helps (docs/RESULTS.md, the rule declared before these runs were evaluated).
#   magscan train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_relative_family_rr_p12_32envs_lambda98_seed2.yaml --max-steps 2500000 --out R
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 512
      buffer_size: 8192
      learning_rate: 1.0e-3
      learning_rate_schedule: linear
      beta: 5.0e-3
      epsilon: 0.2
      lambd: 0.98
      num_epoch: 5
      fused_learner: true
    network_settings:
      hidden_units: 128
      num_layers: 2
      normalize: true
      activation: swish
    reward_signals:
      extrinsic:
        gamma: 0.995
        strength: 1.0
    max_steps: 3000000
    time_horizon: 1024
    summary_freq: 32768
    checkpoint_interval: 250000
env_settings:
  num_envs: 32
  seed: 2
  num_threads: 2
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, builtin, builtin, builtin, builtin, builtin, builtin, "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*"]
