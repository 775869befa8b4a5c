# Continuing the shipped generalist (nodes/policy/trained/ppo_relative_family, stop 30) for another 2.5M steps in its
# own mix (8 built-in + 24 family:*): its config with half the learning rate and seed 11, started from its networks
# and normaliser (--init-from). Stop 31: the 5M-step runs gain on the default stomach and the validation set; does
# the shipped policy, which is strong on the family shapes, gain the same way when it trains on?
#   magscan train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_finetune_generalist_2500k.yaml \
#     --init-from nodes/policy/trained/ppo_relative_family/policy.safetensors --max-steps 2500000 --out R
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 512
      buffer_size: 8192
      learning_rate: 5.0e-4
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
    max_steps: 2500000
    time_horizon: 1024
    summary_freq: 32768
    checkpoint_interval: 250000
env_settings:
  num_envs: 32
  seed: 11
  num_threads: 2
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, builtin, builtin, builtin, builtin, builtin, builtin, "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*", "family:*"]
