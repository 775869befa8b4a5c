#!/usr/bin/env python3
"""Stable-Baselines3 on Pendulum-v1 with the settings of configs/pendulum_{sac,ppo}.yaml: the reference
that issue 10's Pendulum speed and return targets are measured against, run on the same machine with the
same thread count as `magscan train`.

    python3 -m venv /opt/sb3 && /opt/sb3/bin/pip install -r nodes/policy/reference/requirements.txt
    /opt/sb3/bin/python nodes/policy/reference/sb3_pendulum.py sac --threads 1   # or ppo; --steps N

Prints one line: algorithm, steps, wall time of `learn` (s), env-steps/s, and the mean return of 10
deterministic episodes from seeds 1000-1009 (the eval of nodes/policy/README.md). Nothing is written.
`nodes/policy/reference/compare_pendulum.sh` runs it beside `magscan train` and prints the ratio.
"""
import argparse
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.env_util import make_vec_env


def linear(initial):
    """SB3's form of ML-Agents' linear schedule: progress_remaining goes 1 -> 0 over the run."""
    return lambda progress_remaining: progress_remaining * initial


def make(algo, seed):
    if algo == "sac":
        # configs/pendulum_sac.yaml: 2x128 ReLU (SB3's default net for SAC is 2x256: set to 128), batch 512,
        # buffer 512000, lr 5e-4 linear, 100 warm-up steps, tau 0.005, gamma 0.99, one update per step,
        # auto entropy coefficient from 1.0 with target -act_dim (SB3's defaults, also ours).
        env = gym.make("Pendulum-v1")
        return SAC(
            "MlpPolicy", env, learning_rate=linear(5e-4), buffer_size=512_000, learning_starts=100,
            batch_size=512, tau=0.005, gamma=0.99, train_freq=1, gradient_steps=1, ent_coef="auto_1.0",
            policy_kwargs=dict(net_arch=[128, 128], activation_fn=torch.nn.ReLU), seed=seed, device="cpu",
        ), 20_000
    # configs/pendulum_ppo.yaml: rl-baselines3-zoo's Pendulum-v1 settings without gSDE: 4 envs, n_steps
    # 1024, batch 64, 10 epochs, gae 0.95, gamma 0.9, lr 1e-3, clip 0.2, ent 0; SB3's 2x64 tanh.
    env = make_vec_env("Pendulum-v1", n_envs=4, seed=seed)
    return PPO(
        "MlpPolicy", env, n_steps=1024, batch_size=64, n_epochs=10, gae_lambda=0.95, gamma=0.9,
        learning_rate=1e-3, clip_range=0.2, ent_coef=0.0, vf_coef=0.5, max_grad_norm=0.5, seed=seed,
        device="cpu",
    ), 100_000


def evaluate(model):
    env = gym.make("Pendulum-v1")
    returns = []
    for seed in range(1000, 1010):
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("algo", choices=["sac", "ppo"])
    parser.add_argument("--threads", type=int, default=1, help="torch threads (intra-op)")
    parser.add_argument("--steps", type=int, help="env steps (default: the config's max_steps)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    model, steps = make(args.algo, args.seed)
    steps = args.steps or steps
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - start
    print(f"sb3 {args.algo}: {steps} steps in {wall:.1f} s, {steps / wall:.0f} env-steps/s, "
          f"threads {args.threads}, torch {torch.__version__}, eval return {evaluate(model):.1f}")


if __name__ == "__main__":
    main()
