{
  "name": "capsule",
  "trainer": {
    "trainer_type": "ppo",
    "hyperparameters": {
      "batch_size": 512,
      "buffer_size": 4096,
      "learning_rate": 0.005,
      "learning_rate_schedule": "linear",
      "beta": 0.005,
      "beta_schedule": null,
      "epsilon": 0.2,
      "epsilon_schedule": null,
      "lambd": 0.95,
      "num_epoch": 5,
      "shared_critic": false,
      "clip_value": true,
      "value_coef": 0.5,
      "normalize_advantage": true,
      "max_grad_norm": null,
      "log_std_init": 0.0
    }
  },
  "network_settings": {
    "hidden_units": 128,
    "num_layers": 2,
    "normalize": true,
    "activation": "swish",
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
  "max_steps": 100000,
  "time_horizon": 1024,
  "summary_freq": 5000,
  "checkpoint_interval": 100000,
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