"""The figures of one training run, as PNG files: its learning curve, its assistance schedule,
and the orthant timeline, phase portrait and (robots with feet) footfall diagram of an
unassisted rollout of its final policy.

They are what one looks at to see whether the parent's help was withdrawn too early (the curve
drops as the schedule falls) and what gait the policy learned (the orthants it cycles through).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from rl.faces.replay import Replay, run_replay
from rl.learning.experiment import LearningCurve, plot_learning_curves
from toolbox.plots import (
    plot_footfalls,
    plot_orthant_timeline,
    plot_phase_portrait,
    point_markers,
)

__all__ = [
    "plot_assistance_schedule",
    "read_schedule",
    "write_controller_figures",
    "write_run_figures",
]

DPI = 120


def read_schedule(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(steps, |x|, x) of a run's progress.csv: x is (balance, propulsion) per row."""
    with Path(path).open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    return (
        np.array([int(r["step"]) for r in rows]),
        np.array([float(r["assistance"]) for r in rows]),
        np.array([[float(v) for v in r["x"].split()] for r in rows]).reshape(len(rows), -1),
    )


def plot_assistance_schedule(
    steps: np.ndarray, norm: np.ndarray, x: np.ndarray, fig: Figure | None = None
) -> Figure:
    """The assistance x (balance and propulsion, as multiples of the tuned gains) and its norm
    over training, as the schedule set them after each iteration."""
    fig = fig or Figure(figsize=(7.5, 3.5), layout="constrained")
    ax = fig.subplots()
    markers = point_markers(len(steps))
    for column, label in zip(x.T, ("balance", "propulsion"), strict=False):
        ax.plot(steps, column, drawstyle="steps-post", label=label, **markers)
    ax.plot(steps, norm, color="0.3", ls="--", drawstyle="steps-post", label="|x|", **markers)
    ax.set(xlabel="environment steps", ylabel="assistance x", title="Assistance schedule")
    ax.set_ylim(bottom=0.0)
    ax.legend()
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    return path


def write_run_figures(
    run_dir: str | Path,
    out: str | Path,
    seed: int = 0,
    replay: Replay | None = None,
    best: bool = False,
) -> dict[str, str]:
    """Write every figure that applies to the run in `run_dir` into `out`; returns name ->
    path. The rollout is recorded unless `replay` (an unassisted one) is given."""
    run_dir, out = Path(run_dir), Path(out)
    progress = run_dir / "progress.csv"
    if not progress.exists():
        raise FileNotFoundError(f"{progress} not found: is {run_dir} a guidewalk training run?")
    curve, schedule = LearningCurve.read(progress).curve(), read_schedule(progress)
    replay = replay or run_replay(run_dir, seed=seed, best=best)
    automaton = json.loads((run_dir / "config.json").read_text()).get("automaton", "harnack")
    out.mkdir(parents=True, exist_ok=True)  # once the run is known to give its figures
    figures = {
        "learning_curve": plot_learning_curves({run_dir.name: [curve]}, out / "learning_curve.png"),
        "assistance_schedule": _save(
            plot_assistance_schedule(*schedule), out / "assistance_schedule.png"
        ),
    }
    title = f"Unassisted rollout of {run_dir.name} ({replay.times[-1]:.2f} s)"
    figures.update(_rollout_figures(replay, automaton, title, out))
    return {name: str(path) for name, path in figures.items()}


def write_controller_figures(robot: str, out: str | Path, seed: int = 0) -> dict[str, str]:
    """The orthant timeline, phase portrait and footfall diagram of a walk of `robot`'s stepping
    controller (`guidewalk baseline ROBOT`'s, from its start `seed`) into `out`; returns name ->
    path."""
    from rl.faces.replay import controller_replay

    replay = controller_replay(robot, seed)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    title = f"Stepping controller on {robot} ({replay.times[-1]:.2f} s)"
    figures = _rollout_figures(replay, "harnack", title, out)
    return {name: str(path) for name, path in figures.items()}


def _rollout_figures(replay: Replay, automaton: str, title: str, out: Path) -> dict[str, Path]:
    """The figures of one rollout: orthant timeline, phase portrait and, for robots with
    feet, the footfall diagram."""
    figures = {
        "orthant_timeline": _save(
            plot_orthant_timeline(replay.times, replay.states, automaton, title=title),
            out / "orthant_timeline.png",
        ),
        "phase_portrait": _save(
            plot_phase_portrait(replay.states, title=title), out / "phase_portrait.png"
        ),
    }
    if replay.contacts is not None and replay.contacts.any():  # the compass's feet are pinned
        feet_ahead = replay.feet[:, :, 0] - replay.body_positions(replay.pelvis)[:, None, 0]
        figures["footfalls"] = _save(
            plot_footfalls(replay.times, replay.contacts, feet_ahead, title=title),
            out / "footfalls.png",
        )
    return figures
