# configs/capsule_sac_extended_3m.yaml (the shipped SAC's settings) with the hand-fused SAC learner
# (nodes/policy/src/fused_sac.rs) and updates overlapping the environment steps: the fast recipe for capsule
# SAC runs. Run with `magscan train --compute-threads 2`.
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
