# SAC on the extended observation, at the speed of ML-Agents' update order (issue 10, items 2 and 4):
# the shipped SAC's settings (configs/capsule_sac_paper_obs_600k.yaml: Table I, reward x 10, target entropy
# 1.0, one update per 4 steps after 5000 warm-up steps, ReLU, normalisation) with what made PPO beat the
# paper on this task: the extended observation (clock and coverage map: the last few per cent need memory
# of where the camera has been, which the paper observation lacks), gamma 0.995 and the bounds penalty -3
# (configs/capsule_ppo_gamma995_3m.yaml). concurrent_actor_update runs the critic and actor steps side by
# side (`magscan train --compute-threads 2`), 1.6x the update rate of SB3's order on this machine.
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
