# The shipped generalist's 32 environments (8 built-in, 24 family:*) plus 16 free-form ones (stop 39, F7):
# 48 environments, buffer 12,288 (256 steps per environment per update, as the generalist's), seed 3.
#   magscan train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_relative_family_freeform48_seed3.yaml --max-steps 2500000 --out R
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 512
      buffer_size: 12288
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
        gamma: 0.995
        strength: 1.0
    max_steps: 3000000
    time_horizon: 1024
    summary_freq: 32768
    checkpoint_interval: 250000
env_settings:
  num_envs: 48
  seed: 3
  num_threads: 2
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, builtin, builtin, builtin, builtin, builtin, builtin, "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*"]
