# configs/capsule_ppo_gamma995_3m.yaml (trained/ppo_extended's settings) at speed (issue 11's "3M PPO steps in
# <= 10 min"): the hand-fused learner (fused_learner: magscan_policy::fused, the same loss and Adam without
# burn's tensor graph) and the four environments stepped on two threads (num_threads: 2; environments are
# independent, so the same trajectories as on one). Same learning settings; it rounds differently from the
# burn run, so its policy is another sample of the same recipe, not the same bits.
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
      fused_learner: true
    network_settings:
      hidden_units: 128
      num_layers: 2
      normalize: true
      activation: swish
    reward_signals:
      extrinsic:
        gamma: 0.995
        strength: 1.0
    max_steps: 3000000
    time_horizon: 1024
    summary_freq: 32768
    checkpoint_interval: 250000
env_settings:
  num_envs: 4
  seed: 0
  num_threads: 2
  reward:
    out_of_bounds_penalty: -3.0
