# DAgger with a classifier student (issue 9, stop 36): the planner's heading at each replanning as one of 16
# full-speed headings, learned by cross-entropy on the frontier observation, each decision held 0.5 s and kept in
# the planner's workspace (nodes/policy/src/imitation.rs; figures in docs/RESULTS.md). The PPO keys
# shape the student (network_settings) and the episodes (env_settings: one default stomach in four, the others
# drawn from the procedural family, episode seeds from 0); the trainer's own keys are unused.
#   magscan imitate --student classes --observation frontier --world-config configs/world_tall_stomach.yaml \
#     --config configs/imitation_classes_frontier.yaml --rounds 12 --episodes-per-round 8 --out R
behaviors:
  capsule:
    trainer_type: ppo
    network_settings:
      hidden_units: 256
      num_layers: 2
      normalize: true
      activation: swish
env_settings:
  num_envs: 4
  seed: 1
  num_threads: 2
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, "family:*", "family:*", "family:*"]
