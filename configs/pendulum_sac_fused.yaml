# configs/pendulum_sac.yaml (the paper's SAC settings, one update per step, SB3's update order) with the
# hand-fused SAC learner (nodes/policy/src/fused_sac.rs), for the comparison with Stable-Baselines3
# (nodes/policy/reference/compare_pendulum.sh sac_fused).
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
      fused_learner: true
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
