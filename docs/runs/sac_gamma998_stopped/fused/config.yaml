# The shipped SAC's config (configs/capsule_sac_extended_3m.yaml) with a longer horizon, for the last few per
# cent at 150 s (issue 10, item 2). Extending the shipped run to 5.5M steps raised coverage at 60 s and lowered it
# at 150 s (docs/runs/sac_extended_to_5500k/): with gamma 0.995 (a 20 s horizon) the last patches at 120-150 s
# are worth little. gamma 0.998 (a 50 s horizon). The bounds penalty grows with it so that leaving still costs
# more than idling to the end: the idle penalty's discounted sum over a whole episode is
# 0.01 (1 - 0.998^1500) / (1 - 0.998) = 4.75 < 6. With the fused SAC learner and the updates overlapping the
# environment steps (configs/capsule_sac_extended_3m_fused.yaml), run with `--compute-threads 2`.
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
        gamma: 0.998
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
    out_of_bounds_penalty: -6.0
