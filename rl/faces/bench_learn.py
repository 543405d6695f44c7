"""`guidewalk bench learn`: this project's learner against Stable-Baselines3's TD3, on the same
environment, reward, budget, seeds and evaluation, so that the gap between them stays visible.

Both train `steps` environment steps per seed. Every `eval_every` steps each is evaluated
unassisted from 5 perturbed starts, and its best policy kept by the trainer's rule (success rate,
gait-band criteria met, median distance); at the end the best policy is evaluated from 20 other
starts (`rl.learning.evaluation`). SB3's TD3 is `rl.learning.sb3_baseline`'s: SB3's defaults at
the sizes a user would pick for this task (the learner's hidden layers, 64-64 by default,
Gaussian noise 0.1, batch 256, learning_starts 1000), no parent.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from rl.learning.config import TrainConfig
from rl.learning.evaluation import evaluate_run
from rl.learning.run_dir import RunDir
from rl.learning.sb3_baseline import train_sb3
from rl.learning.trainer import Trainer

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


def _ours(config: TrainConfig) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as folder:
        Trainer(replace(config, eval_episodes=SELECTION_STARTS), folder).run(progress=False)
        return _final(config, folder)


def _sb3_td3(config: TrainConfig) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as folder:
        train_sb3(replace(config, eval_episodes=SELECTION_STARTS), folder, "td3")
        return _final(config, folder)


def _final(config: TrainConfig, folder: str) -> dict[str, Any]:
    """The best policy's figures from FINAL_STARTS starts (the start seeds from config.seed);
    none kept (every evaluation fell from every start) counts as falling from all."""
    if not RunDir(folder).policy_path(best=True).exists():
        return {"distance": 0.0, "success_rate": 0.0, "falls": FINAL_STARTS, "in_band": False}
    return _figures(evaluate_run(folder, FINAL_STARTS, seed=config.seed, best=True))
