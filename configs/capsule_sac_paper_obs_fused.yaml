# configs/capsule_sac_paper_obs_fast.yaml (the shipped stop-21 SAC's settings with both speed keys) with the
# hand-fused SAC learner (nodes/policy/src/fused_sac.rs): the same update by hand over gemm, no tensor graph.
# Run with `magscan train --compute-threads 2`; docs/RESULTS.md ("Learner arithmetic") has its env-steps/s
# against the shipped config's (issue 10: 2x).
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
