"""`guidewalk bench learn`: this project's learner against Stable-Baselines3's TD3, on the same
environment, reward, budget, seeds and evaluation, so that the gap between them stays visible.

Both train `steps` environment steps per seed. Every `eval_every` steps each is evaluated
unassisted from 5 perturbed starts, and its best policy kept by the trainer's rule (success rate,
gait-band criteria met, median distance); at the end the best policy is evaluated from 20 other
starts (`rl.learning.evaluation`). SB3's TD3 runs with SB3's defaults at the sizes a user would
pick for this task: 64-64 networks, Gaussian noise 0.1, batch 256, learning_starts 1000, no parent.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from rl.learning.config import TrainConfig
from rl.learning.evaluation import evaluate_policy, make_evaluation_env, selection_rank, summarise
from rl.learning.trainer import Trainer
from rl.profiles import profile

__all__ = ["benchmark_learning"]

SELECTION_STARTS = 5
FINAL_STARTS = 20


def benchmark_learning(
    config: TrainConfig,
    seeds: int,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Per seed 0..seeds-1, the best policy's 20-start figures for `config`'s learner (it
    trains as `guidewalk train` would) and for SB3's TD3 (no parent), and the medians."""
    if seeds < 1:
        raise ValueError(f"seeds must be at least 1, got {seeds}")
    rows: dict[str, list[dict[str, Any]]] = {"guidewalk": [], "sb3_td3": []}
    for seed in range(seeds):
        run = replace(config, seed=seed)
        rows["guidewalk"].append(_ours(run))
        rows["sb3_td3"].append(_sb3_td3(run))
        if progress:
            progress(f"seed {seed}: {rows['guidewalk'][-1]} | {rows['sb3_td3'][-1]}")
    return {
        "robot": config.robot,
        "steps": config.steps,
        "seeds": seeds,
        "learner": {"parent": config.parent, "reward": config.reward, **_learner(config)},
        **{
            name: {
                "per_seed": per_seed,
                **{
                    f"median_{key}": float(np.median([r[key] for r in per_seed]))
                    for key in ("distance", "success_rate")
                },
            }
            for name, per_seed in rows.items()
        },
    }


def _learner(config: TrainConfig) -> dict[str, Any]:
    d = config.ddpg
    return {
        "td3": d.twin_critics,
        "learning_starts": d.learning_starts,
        "final_init": d.final_init,
        "hidden": list(d.hidden),
    }


def _figures(summary: dict[str, Any]) -> dict[str, Any]:
    return {
        "distance": summary["distance_10s"],
        "success_rate": summary["success_rate"],
        "falls": summary["falls"],
        "in_band": summary.get("in_band", False),
    }


def _final(config: TrainConfig, policy: Callable[[np.ndarray], np.ndarray]) -> dict[str, Any]:
    env = make_evaluation_env(config)
    try:
        rollouts = evaluate_policy(env, policy, FINAL_STARTS, seed=config.seed)
        band = config.profile().gait_band
        mass = _mass(config, env)
        return _figures(summarise(rollouts, mass, band, env.unwrapped.episode_duration))
    finally:
        env.close()


def _mass(config: TrainConfig, env: Any) -> float:
    """The mass of the walker `env` was built from (the compass's is not the registry's)."""
    from controllers.parent import body_properties
    from rl.learning.config import env_description

    return body_properties(config.robot, env_description(env)).mass


def _ours(config: TrainConfig) -> dict[str, Any]:
    from rl.learning.ddpg import DDPG

    with tempfile.TemporaryDirectory() as folder:
        Trainer(replace(config, eval_episodes=SELECTION_STARTS), folder).run(progress=False)
        best = Path(folder) / "best_policy.pt"
        if not best.exists():
            return {"distance": 0.0, "success_rate": 0.0, "falls": FINAL_STARTS, "in_band": False}
        agent = DDPG.load(best)
        return _final(config, lambda obs: agent.predict(obs)[0])


def _sb3_td3(config: TrainConfig) -> dict[str, Any]:
    try:
        from stable_baselines3 import TD3
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.logger import Logger
        from stable_baselines3.common.noise import NormalActionNoise
    except ImportError:
        raise ValueError("bench learn needs stable-baselines3 (the dev extra)") from None
    from rl.learning.config import make_env

    unassisted = replace(config, parent="none")
    env = make_env(unassisted.resolved())
    act_dim = env.action_space.shape[0]
    model = TD3(
        "MlpPolicy",
        env,
        learning_starts=1000,
        batch_size=256,
        action_noise=NormalActionNoise(np.zeros(act_dim), 0.1 * np.ones(act_dim)),
        policy_kwargs={"net_arch": list(config.ddpg.hidden)},
        seed=config.seed,
        device="cpu",
        verbose=0,
    )
    model.set_logger(Logger(folder=None, output_formats=[]))
    evaluation_env = make_evaluation_env(unassisted)
    mass = _mass(unassisted, evaluation_env)
    band = profile(config.robot).gait_band
    best: dict[str, Any] = {"rank": (-np.inf,), "params": None}

    class KeepBest(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % config.eval_every == 0:
                rollouts = evaluate_policy(
                    evaluation_env, _deterministic(model), SELECTION_STARTS, config.seed + 10_000
                )
                s = summarise(rollouts, mass, band, evaluation_env.unwrapped.episode_duration)
                rank = selection_rank(s)
                if rank > best["rank"]:
                    params = model.policy.state_dict()
                    best["rank"] = rank
                    best["params"] = {k: v.detach().clone() for k, v in params.items()}
            return True

    model.learn(config.steps, callback=KeepBest())
    evaluation_env.close()
    if best["params"] is None:
        return {"distance": 0.0, "success_rate": 0.0, "falls": FINAL_STARTS, "in_band": False}
    model.policy.load_state_dict(best["params"])
    return _final(unassisted, _deterministic(model))


def _deterministic(model: Any) -> Callable[[np.ndarray], np.ndarray]:
    return lambda obs: model.predict(obs, deterministic=True)[0]
