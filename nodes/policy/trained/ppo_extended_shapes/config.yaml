# PPO as configs/capsule_ppo_ext_gamma995_3m.yaml (the shipped trained/ppo_extended: gamma 0.995, 3M steps,
# bounds penalty -3) on the eight stomach shapes of configs/capsule_ppo_shapes_1500k.yaml (the default and
# builtin:101-107, one per environment), for a policy that copes with stomachs it has not seen.
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 512
      buffer_size: 4096
      learning_rate: 1.0e-3
      learning_rate_schedule: linear
      beta: 5.0e-3
      epsilon: 0.2
      lambd: 0.95
      num_epoch: 5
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
  num_envs: 8
  seed: 0
  num_threads: 1
  reward:
    out_of_bounds_penalty: -3.0
  stomachs: [builtin, "builtin:101", "builtin:102", "builtin:103", "builtin:104", "builtin:105", "builtin:106", "builtin:107"]
