# SAC, Table I hyperparameters except: one update per 4 environment steps after 5000 warm-up steps
# (one update per step is 4x the wall time on 2 cores), ReLU hidden units (an update costs half of
# Swish's in burn flex: 7 vs 15 ms), observation normalisation on (the positions are centimetres in metres:
# without it the earlier 300k-step run learned nothing, 7.7 % coverage), a 500k-step budget, and the
# bounds penalty of configs/capsule_ppo_1500k.yaml (-2 instead of -0.1; see there why).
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
      steps_per_update: 4
      init_entcoef: 1.0
    network_settings:
      hidden_units: 128
      num_layers: 2
      normalize: true
      activation: relu
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 1.0
    max_steps: 500000
    time_horizon: 1024
    summary_freq: 20000
    checkpoint_interval: 100000
env_settings:
  num_envs: 4
  seed: 0
  num_threads: 1
  reward:
    out_of_bounds_penalty: -2.0
