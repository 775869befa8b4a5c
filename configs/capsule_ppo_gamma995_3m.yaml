# PPO as configs/capsule_ppo_1500k.yaml but with gamma 0.995 (a 200-step, 20 s horizon instead of 10 s, so
# finding the last unseen patches across the stomach pays back within the horizon) and 3M steps (the
# paper's budget). The bounds penalty goes to -3 so that it still exceeds the discounted cost of idling to
# the time limit, 0.01 / (1 - 0.995) = 2. trained/ppo_extended is this file with --observation extended.
# (Its run directory's config.yaml is this file under its first name, capsule_ppo_ext_gamma995_3m.yaml.)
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
  num_envs: 4
  seed: 0
  num_threads: 1
  reward:
    out_of_bounds_penalty: -3.0
