# The shipped generalist's config (configs/capsule_ppo_relative_family_rr_p12_32envs_seed3.yaml) with seed 1 and
# the hard forms drawn more often (issue 9, stop 37): of the 32 environments, 8 run the default stomach, 8 draw
# `family:*` (any form), 8 `family:cascade:*` and 8 `family:bean:*`: of the family episodes about 4/9 are then
# cascades, 4/9 beans and 1/9 J forms (1/3 each with `family:*` alone). The generalist loses most to the planner
# on cascades and the large bean (docs/RESULTS.md, "Stop 37").
#   magscan train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_relative_family_hardforms_seed1.yaml --max-steps 2500000 --out R
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 512
      buffer_size: 8192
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
  num_envs: 32
  seed: 1
  num_threads: 2
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, builtin, builtin, builtin, builtin, builtin, builtin, "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:cascade:*", "family:cascade:*", "family:cascade:*", "family:cascade:*", "family:cascade:*", "family:cascade:*", "family:cascade:*", "family:cascade:*", "family:bean:*", "family:bean:*", "family:bean:*", "family:bean:*", "family:bean:*", "family:bean:*", "family:bean:*", "family:bean:*"]
