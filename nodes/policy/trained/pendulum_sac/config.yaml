# SAC on Pendulum-v1 with the paper's SAC settings (Table I: 2x128, batch 512, tau 0.005,
# gamma 0.99, lr 5e-4 linear) and one update per environment step, 20k steps.
# ReLU hidden units and 100 random warm-up steps match Stable-Baselines3's SAC, the reference.
behaviors:
  pendulum:
    trainer_type: sac
    hyperparameters:
      batch_size: 512
      buffer_size: 512000
      learning_rate: 5.0e-4
      learning_rate_schedule: linear
      buffer_init_steps: 100
      tau: 0.005
      steps_per_update: 1
      init_entcoef: 1.0
    network_settings:
      hidden_units: 128
      num_layers: 2
      normalize: false
      activation: relu
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    max_steps: 20000
    time_horizon: 200
    summary_freq: 1000
    checkpoint_interval: 5000
env_settings:
  num_envs: 1
  seed: 0
  num_threads: 1
