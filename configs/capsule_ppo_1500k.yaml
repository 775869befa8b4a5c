# PPO with the paper's Table I hyperparameters, 1.5M steps (half the paper's 3M: the 2-core budget),
# and one change to the reward (env_settings.reward): leaving the bounds costs -2 instead of Algorithm 2's
# -0.1. With -0.1, ten idle steps (-0.01 each) cost as much as ending the episode, so once coverage stops
# growing the optimal policy drives the magnet out of bounds; a policy that knows the time (extended
# observation) learned exactly that (11 of 20 evaluation episodes ended on magnet_bounds). -2 exceeds the
# discounted cost of idling to the time limit, 0.01 / (1 - 0.99) = 1.
# The shipped trained/ppo (paper observation) uses this file (and an earlier extended-observation run, since
# replaced by configs/capsule_ppo_gamma995_3m.yaml).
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
    max_steps: 1500000
    time_horizon: 1024
    summary_freq: 32768
    checkpoint_interval: 250000
env_settings:
  num_envs: 4
  seed: 0
  num_threads: 1
  reward:
    out_of_bounds_penalty: -2.0
