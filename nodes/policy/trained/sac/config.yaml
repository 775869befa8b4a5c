# The shipped SAC's settings on the fused learner (configs/capsule_sac_extended_3m_fused.yaml) with the reward
# relative to what is still unseen (issue 10, item 2: the last per cent at 150 s). With the paper's reward
# (0.1 per point of coverage) going from 95 to 98 % is worth 3 % of an episode's return, and extending the
# shipped run to 5.5M steps traded coverage at 150 s for coverage at 60 s (docs/runs/sac_extended_to_5500k/);
# a longer horizon instead (gamma 0.998, configs/capsule_sac_extended_gamma998_3m.yaml) learned far slower.
# `gain_relative_to_unseen` pays 0.1 per point of the share still unseen (the same as the paper's at 0 %), so
# 95 -> 98 % is worth as much as 0 -> 60 %. Run with `magscan train --compute-threads 2`.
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
      concurrent_actor_update: true
      overlap_env_steps: true
      fused_learner: true
    network_settings:
      hidden_units: 128
      num_layers: 2
      normalize: true
      activation: relu
    reward_signals:
      extrinsic:
        gamma: 0.995
        strength: 10.0
    max_steps: 3000000
    time_horizon: 1024
    summary_freq: 20000
    checkpoint_interval: 100000
env_settings:
  num_envs: 4
  seed: 0
  num_threads: 1
  reward:
    out_of_bounds_penalty: -3.0
    gain_relative_to_unseen: true
