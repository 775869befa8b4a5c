# configs/pendulum_sac.yaml in ML-Agents' update order (concurrent_actor_update: the critic and actor steps side
# by side on two compute threads, magscan train --compute-threads 2) with the updates made while the environment
# steps (overlap_env_steps); issue 10's Pendulum speed figure.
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
      concurrent_actor_update: true
      overlap_env_steps: true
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
