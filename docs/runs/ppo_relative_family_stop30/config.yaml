# configs/capsule_ppo_relative_family_rr_p12_32envs.yaml (seed 1) with seed 3: more seeds of the 32-environment
# config, each chosen or not by the same rule (default stomach and unseen family shapes; never the held-out set).
#   magscan train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_relative_family_rr_p12_32envs_seed3.yaml --max-steps 2500000 --out R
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
  num_envs: 32
  seed: 3
  num_threads: 2
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, builtin, builtin, builtin, builtin, builtin, builtin, "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*"]
