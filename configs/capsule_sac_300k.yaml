# SAC, Table I hyperparameters except the update ratio (one update per 8 environment steps, after 5000
# warm-up steps), no normalisation, 300k steps: an earlier run that learned nothing (7.7 % coverage); kept to show
# why capsule_sac_500k.yaml (the shipped SAC) normalises observations.
behaviors:
  capsule:
    trainer_type: sac
    hyperparameters:
      batch_size: 512
      buffer_size: 512000
      learning_rate: 5.0e-4
      learning_rate_schedule: linear
      buffer_init_steps: 5000
      tau: 0.005
      steps_per_update: 8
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
    max_steps: 300000
    time_horizon: 1024
    summary_freq: 15000
    checkpoint_interval: 150000
env_settings:
  num_envs: 4
  seed: 0
  num_threads: 1
