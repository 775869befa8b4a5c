# Fine-tuning the stop-29 generalist (then in nodes/policy/trained/ppo_relative_family; since stop 30 in git history:
# `git show 40b4a87:nodes/policy/trained/ppo_relative_family/policy.safetensors > stop29.safetensors`) on mostly new family shapes:
# configs/capsule_ppo_finetune_mix.yaml with 2 built-in + 14 `family:*` environments (the generalist: 4 + 12;
# configs/capsule_ppo_finetune_family_only.yaml: 0 + 16), started from its networks and normaliser:
#   magscan train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_finetune_mostly_family.yaml \
#     --init-from stop29.safetensors --max-steps 1000000 --out R
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 512
      buffer_size: 4096
      learning_rate: 3.0e-4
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
  num_envs: 16
  seed: 7
  num_threads: 2
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*"]
