# SAC on the paper observation, from the SAC diagnosis (nodes/policy/README.md, "Why SAC lagged"):
# Table I hyperparameters except: reward x 10 (reward_signals.extrinsic.strength; Algorithm 2's rewards of
# 0.1·ΔC are tiny against the entropy bonus, so the critic's values were dominated by α·H for the first
# ~50k steps), one update per 4 environment steps after 5000 warm-up steps, ReLU, observation
# normalisation on, the bounds penalty -2 of the PPO configs, a 600k-step budget (one session here), and
# target_entropy 1.0 (PPO's final entropy on this task; with the default -2 coverage fell as the entropy fell).
# The paper observation: at equal steps SAC learned far faster on it than on the extended one.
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
      target_entropy: 1.0
    network_settings:
      hidden_units: 128
      num_layers: 2
      normalize: true
      activation: relu
    reward_signals:
      extrinsic:
        gamma: 0.99
        strength: 10.0
    max_steps: 600000
    time_horizon: 1024
    summary_freq: 20000
    checkpoint_interval: 100000
env_settings:
  num_envs: 4
  seed: 0
  num_threads: 1
  reward:
    out_of_bounds_penalty: -2.0
