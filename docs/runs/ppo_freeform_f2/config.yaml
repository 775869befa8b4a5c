# Fine-tuning the shipped generalist on the free-form mix (stop 39): configs/capsule_ppo_relative_family_freeform_seed3.yaml
# with a third of the learning rate (as stop 30's fine-tuning) and seed 7, 1M steps.
#   magscan train --env capsule --observation relative --world-config configs/world_tall_stomach.yaml \
#     --config configs/capsule_ppo_finetune_freeform.yaml --init-from nodes/policy/trained/ppo_relative_family/policy.safetensors \
#     --max-steps 1000000 --out R
behaviors:
  capsule:
    trainer_type: ppo
    hyperparameters:
      batch_size: 512
      buffer_size: 8192
      learning_rate: 3.3e-4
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
  seed: 7
  num_threads: 2
  reward:
    out_of_bounds_penalty: -12.0
    gain_relative_to_unseen: true
  stomachs: [builtin, builtin, builtin, builtin, builtin, builtin, builtin, builtin, "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*", "family:*", "freeform:*"]
