"""Rollouts of a policy and the figures a researcher judges a gait by.

A rollout records, beside the return, every heel strike (time, landing leg, where the foot
landed) and the mechanical work of the actuators, from which `toolbox.gait_metrics` gives the
step symmetry, the step-period variation and the cost of transport.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from controllers.parent import body_properties
from rl.learning.config import env_description, make_env
from rl.learning.run_dir import RunDir
from toolbox.gait_metrics import Touchdown, cost_of_transport, step_metrics

__all__ = ["Policy", "Rollout", "evaluate_policy", "evaluate_run", "rollout", "summarise"]

Policy = Callable[[np.ndarray], np.ndarray]
"""Observation -> action in [-1, 1] (deterministic for evaluation)."""


@dataclass
class Rollout:
    """One episode's outcome."""

    episode_return: float = 0.0
    distance: float = 0.0
    """Stance-foot travel from the start (m), as the environment reports it."""
    duration: float = 0.0
    fell: bool = False
    unstable: bool = False
    cycle_adherence: float = 0.0
    work: float = 0.0
    """Mechanical work of the actuators, sum of |force x velocity| dt, sampled once per
    control step (J)."""
    touchdowns: list[Touchdown] = field(default_factory=list)

    @property
    def mean_speed(self) -> float:
        return self.distance / self.duration if self.duration > 0 else 0.0


def rollout(env: gym.Env, policy: Policy, seed: int | None = None) -> Rollout:
    """Run one episode of `policy` in `env` (a guidewalk walking environment)."""
    base = env.unwrapped
    obs, _ = env.reset(seed=seed)
    result = Rollout()
    done = False
    info: dict[str, Any] = {}
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        result.episode_return += float(reward)
        data = base.data
        result.work += float(np.abs(data.actuator_force * data.actuator_velocity).sum()) * base.dt
        if info["touchdown"]:
            stance = info["stance"]
            foot_x = base.gait.foot_position(stance)[0]
            result.touchdowns.append(Touchdown(float(data.time), int(stance), float(foot_x)))
        done = terminated or truncated
    result.fell = bool(terminated)
    result.unstable = bool(info.get("unstable", False))
    result.distance = float(info["distance"])
    result.duration = float(info["episode_time"])
    result.cycle_adherence = float(info["cycle_adherence"])
    return result


def evaluate_policy(
    env: gym.Env, policy: Policy, episodes: int = 1, seed: int = 0
) -> list[Rollout]:
    """`episodes` rollouts with seeds seed, seed + 1, ..."""
    return [rollout(env, policy, seed + k) for k in range(episodes)]


def summarise(rollouts: Sequence[Rollout], mass: float, gravity: float = 9.81) -> dict[str, Any]:
    """Means over rollouts of what `guidewalk evaluate` prints; distances are per episode (10 s
    by default, so `distance_10s`)."""
    metrics = [step_metrics(r.touchdowns) for r in rollouts]
    cot = [cost_of_transport(r.work, mass, r.distance, gravity) for r in rollouts]
    summary: dict[str, Any] = {
        "episodes": len(rollouts),
        "return": float(np.mean([r.episode_return for r in rollouts])),
        "distance_10s": float(np.mean([r.distance for r in rollouts])),
        "mean_speed": float(np.mean([r.mean_speed for r in rollouts])),
        "falls": int(sum(r.fell for r in rollouts)),
        "unstable": int(sum(r.unstable for r in rollouts)),
        "cycle_adherence": float(np.mean([r.cycle_adherence for r in rollouts])),
        "cost_of_transport": float(np.mean(cot)),
    }
    for key in metrics[0]:
        summary[key] = (
            float(np.nanmean([m[key] for m in metrics]))
            if any(np.isfinite(m[key]) for m in metrics)
            else float("nan")
        )
    return summary


def evaluate_run(
    out: str | Path, episodes: int = 3, seed: int = 0, best: bool = False
) -> dict[str, Any]:
    """Unassisted deterministic rollouts of a run's final (or best) policy: gait metrics
    (means over the episodes) and each episode's distance and fall."""
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    agent, config = RunDir(out).load_policy(best=best)
    env = make_env(config)
    try:
        rollouts = evaluate_policy(env, lambda obs: agent.predict(obs)[0], episodes, seed)
        mass = body_properties(config.robot, env_description(env)).mass
    finally:
        env.close()
    return {
        "run": str(out),
        "robot": config.robot,
        "reward": config.reward,
        "parent": config.parent,
        "policy": RunDir(out).policy_path(best).name,
        **summarise(rollouts, mass),
        # the means hide a policy that walks 15 m from one start and stands from the next
        "episode_distances": [r.distance for r in rollouts],
        "episode_falls": [r.fell for r in rollouts],
    }
