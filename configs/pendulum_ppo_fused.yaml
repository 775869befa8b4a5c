# configs/pendulum_ppo.yaml with the hand-fused learner (magscan_policy::fused: the same loss, clipping
# and Adam without burn's tensor graph; issue 10, item 4). PPO on Pendulum-v1 with rl-baselines3-zoo's
# settings for Pendulum-v1 (4 envs, n_steps 1024, gae_lambda 0.95, gamma 0.9, n_epochs 10, ent_coef 0,
# lr 1e-3 constant, clip 0.2) and SB3's PPO defaults otherwise (batch 64, 2x64 tanh, vf_coef 0.5,
# max_grad_norm 0.5, no value clipping, per-buffer advantage normalisation). No gSDE (not implemented).
behaviors:
  pendulum:
    trainer_type: ppo
    hyperparameters:
      batch_size: 64
      buffer_size: 4096
      learning_rate: 1.0e-3
      learning_rate_schedule: constant
      beta: 0.0
      epsilon: 0.2
      lambd: 0.95
      num_epoch: 10
      clip_value: false
      value_coef: 0.5
      max_grad_norm: 0.5
      fused_learner: true
    network_settings:
      hidden_units: 64
      num_layers: 2
      normalize: false
      activation: tanh
    reward_signals:
      extrinsic:
        gamma: 0.9
        strength: 1.0
    max_steps: 100000
    time_horizon: 1024
    summary_freq: 4096
    checkpoint_interval: 50000
env_settings:
  num_envs: 4
  seed: 0
  num_threads: 1
