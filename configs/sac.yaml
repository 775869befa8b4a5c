# SAC with the paper's Table I hyperparameters, in ML-Agents' trainer YAML shape.
# steps_per_update: 1 is ML-Agents' default (one update per environment step); raise it (e.g. 4)
# to trade sample efficiency for wall time on a small machine.
behaviors:
  capsule:
    trainer_type: sac
    hyperparameters:
      batch_size: 512
      buffer_size: 512000
      learning_rate: 5.0e-4
      learning_rate_schedule: linear
      buffer_init_steps: 0
      tau: 0.005
      steps_per_update: 1
      init_entcoef: 1.0
    network_settings:
      hidden_units: 128
      num_layers: 2
      normalize: false
      activation: swish
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    max_steps: 3000000
    time_horizon: 1024
    summary_freq: 15000
    checkpoint_interval: 150000
env_settings:
  num_envs: 1
  seed: 0
  num_threads: 1
