# As configs/capsule_ppo_relative_family_3m.yaml with 4 of the 16 environments on the default stomach (not 2)
# and seed 1: more of the data on the default stomach, where the paper's 72.87 / 94.66 / 98.04 % is the bar.
#
# The generalist (issue 9): PPO as configs/capsule_ppo_shapes_gamma995_3m.yaml (gamma 0.995, 3M steps,
# bounds penalty -3) with the relative observation (`--observation relative`: position in the stomach's
# extent, magnet relative to the capsule, the extent, wall distances from the camera) and a new stomach
# every episode: 14 of the 16 environments draw `family:*` (the family shape of the episode's seed: j, bean
# or cascade, 250-1000 ml, tilted, folded), 2 run the default stomach. Trained in the tall-stomach world
# (configs/world_tall_stomach.yaml), in which the 900 ml outside mesh does not fling the capsule:
#   magscan train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_relative_family_3m.yaml --out runs/ppo_relative_family_3m
# Training episode seeds are 0 + env + 16 k, so training sees family shapes 0..~2100; the held-out set
# (configs/stomachs_heldout.txt) has none of them, and `--stomach 'family:*' --seed 1000000` draws unseen ones.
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
        gamma: 0.995
        strength: 1.0
    max_steps: 3000000
    time_horizon: 1024
    summary_freq: 32768
    checkpoint_interval: 250000
env_settings:
  num_envs: 16
  seed: 1
  num_threads: 1
  reward:
    out_of_bounds_penalty: -3.0
  stomachs: [builtin, builtin, builtin, builtin, "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*"]
