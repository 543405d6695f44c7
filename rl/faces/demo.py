"""The main job: the analytic core's figures, then Model p+or trained on the compass walker and
evaluated unassisted."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from rl.learning.config import TrainConfig
from rl.learning.evaluation import evaluate_run
from rl.learning.experiment import LearningCurve, plot_learning_curves
from rl.learning.run_dir import RunDir
from rl.learning.trainer import train
from rl.profiles import profile
from toolbox.demo import render_demo as render_analysis
from toolbox.demo import run_demo as run_analysis

__all__ = ["render_demo", "run_demo"]

EPISODES = 20
"""Perturbed starts of the demo's evaluations."""


def run_demo(out: Path, steps: int = 100_000, seed: int = 0, progress: bool = True) -> dict:
    """Analysis figures, a p+or training run in out/p+or, unassisted evaluations of its final
    policy and of its best (best_policy.pt: DDPG can lose a gait it found), and its learning
    curve. The demo's own run folder is replaced on every call."""
    out = Path(out)
    config = TrainConfig(robot="compass", reward="or", parent="tuned", steps=steps, seed=seed)
    analysis = run_analysis(out)  # after the configuration is known to be valid: no stray folder
    run = out / "p+or"
    train(config, run, progress=progress, overwrite=True)
    evaluation = evaluate_run(run, episodes=EPISODES, seed=seed)
    has_best = RunDir(run).policy_path(best=True).exists()  # absent if every evaluation fell
    best = evaluate_run(run, episodes=EPISODES, seed=seed, best=True) if has_best else None
    threshold = profile("compass").walking_threshold
    log = LearningCurve.read(run / RunDir.PROGRESS)
    reached, _ = log.walking_record(threshold)
    curve = plot_learning_curves({"p+or": [log.curve()]}, out / "learning_curve.png")
    return {
        "analysis": analysis,
        "training": {
            "run": str(run),
            "steps": steps,
            "seed": seed,
            "policy": str(run / "policy.pt"),
        },
        "evaluation": evaluation,
        "best_evaluation": best,
        "steps_to_walk": reached,
        "walking_threshold": threshold,
        "learning_curve": str(curve),
    }


def render_demo(result: dict[str, Any]) -> str:
    threshold, reached = result["walking_threshold"], result["steps_to_walk"]
    lines = [
        render_analysis(result["analysis"]),
        "",
        f"Model p+or on the compass walker: {result['training']['steps']} steps, "
        f"seed {result['training']['seed']}; policy {result['training']['policy']}",
        f"  first walked {threshold:g} m unassisted without a fall at step {reached:.0f}"
        if not math.isnan(reached)
        else f"  never walked {threshold:g} m unassisted without a fall",
    ]
    for label, e in (
        ("final policy", result["evaluation"]),
        ("best policy", result["best_evaluation"]),
    ):
        if e is None:
            lines.append(f"  {label}: none (every evaluation fell)")
            continue
        lines += [
            f"  {label}, unassisted, 10 s, median of {e['episodes']} perturbed starts: "
            f"distance {e['distance_10s']:.2f} m, speed {e['speed']:.2f} m/s, falls "
            f"{e['falls']}, success {e['success_rate']:.0%}, cycle adherence "
            f"{e['cycle_adherence']:.2f}, gait band: "
            + ("in" if e.get("in_band") else f"out ({', '.join(e.get('failed', []))})"),
            f"    step symmetry (length, time) {e['symmetry_index_length']:.3f}, "
            f"{e['symmetry_index_time']:.3f}; period CV {e['step_period_cv']:.3f}; "
            f"cost of transport {e['cost_of_transport']:.3f}",
        ]
    lines.append(f"  learning curve: {result['learning_curve']}")
    return "\n".join(lines)
