{
  "name": "capsule",
  "trainer": {
    "trainer_type": "sac",
    "hyperparameters": {
      "batch_size": 512,
      "buffer_size": 512000,
      "learning_rate": 0.001,
      "learning_rate_schedule": "linear",
      "buffer_init_steps": 5000,
      "tau": 0.005,
      "steps_per_update": 4.0,
      "init_entcoef": 1.0,
      "save_replay_buffer": false,
      "reward_signal_steps_per_update": null
    }
  },
  "network_settings": {
    "hidden_units": 128,
    "num_layers": 2,
    "normalize": true,
    "activation": "relu",
    "vis_encode_type": null,
    "memory": null,
    "goal_conditioning_type": null
  },
  "reward_signals": {
    "extrinsic": {
      "gamma": 0.99,
      "strength": 1.0
    }
  },
  "max_steps": 60000,
  "time_horizon": 1024,
  "summary_freq": 3000,
  "checkpoint_interval": 60000,
  "env_settings": {
    "num_envs": 4,
    "seed": 0,
    "num_threads": 1,
    "reward": {
      "gain_scale": 0.1,
      "gain_threshold_pct": 0.02,
      "idle_penalty": -0.01,
      "out_of_bounds_penalty": -2.0,
      "max_capsule_speed_mps": 0.5,
      "capsule_bounds_margin_m": 0.002,
      "magnet_bounds_m": 0.15
    }
  }
}