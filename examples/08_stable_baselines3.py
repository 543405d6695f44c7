"""guidewalk's environments with Stable-Baselines3: TD3 on guidewalk/Compass-v0.

The environments are ordinary gymnasium environments once `rl` is imported (which registers
them), so any library that takes a gymnasium environment can train on them. Trains SB3's TD3 for
a few thousand steps with the orthant reward, evaluates it deterministically with guidewalk's
gait metrics and saves the model (OUT/td3_compass.zip) and SB3's log (OUT/sb3_log). --quick
trains 300 steps on 2-s episodes.
"""

import argparse
from pathlib import Path

import gymnasium as gym
from stable_baselines3 import TD3
from stable_baselines3.common.logger import configure

import rl  # noqa: F401  (registers the guidewalk environments)
from rl.learning.config import reward_weights
from rl.learning.evaluation import evaluate_policy, summarise

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out"))
parser.add_argument("--steps", type=int, default=5_000)
parser.add_argument("--quick", action="store_true")
args = parser.parse_args()

steps, seconds = (300, 2.0) if args.quick else (args.steps, 10.0)
env = gym.make("guidewalk/Compass-v0", rewards=reward_weights("or"), episode_duration=seconds)
model = TD3("MlpPolicy", env, learning_starts=100, policy_kwargs={"net_arch": [64, 64]}, seed=0)
model.set_logger(configure(str(args.out / "sb3_log"), ["stdout", "csv"]))  # not /tmp/SB3-<date>
model.learn(total_timesteps=steps, log_interval=1)  # a log row per episode
rollouts = evaluate_policy(env, lambda obs: model.predict(obs, deterministic=True)[0], episodes=1)
result = summarise(rollouts, mass=env.unwrapped.params.total_mass)
distance, falls = result["distance_10s"], result["falls"]
print(f"TD3 after {steps} steps: {distance:.2f} m in {seconds:g} s, falls {falls}")
args.out.mkdir(parents=True, exist_ok=True)
model.save(args.out / "td3_compass.zip")
print("model:", args.out / "td3_compass.zip")
