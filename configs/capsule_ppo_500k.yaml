# PPO with the paper's Table I hyperparameters and the paper's reward, 500k steps: a quick run (~7 min alone).
# The shipped policies come from capsule_ppo_1500k.yaml.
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
        gamma: 0.99
        strength: 1.0
    max_steps: 500000
    time_horizon: 1024
    summary_freq: 16384
    checkpoint_interval: 100000
env_settings:
  num_envs: 4
  seed: 0
  num_threads: 1
