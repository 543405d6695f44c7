"""Tuning the stepping controller's gains (`controllers.stepping`) by CMA-ES over MuJoCo rollouts,
against the robot's gait band.

Each candidate walks the robot's evaluation environment (the profile's, unassisted, with its
evaluation start noise) from `episodes` perturbed starts, every other one pushed at the pelvis;
its cost (`band_cost`) pays the distance walked up to the band's speed, and charges falls and
every band criterion the median walk misses, by how far it misses, so that the search is led
into the band rather than only told that it is outside. Hansen's `cma` package runs the search
(ask/tell) in gains scaled to [0, 1] over `SEARCH_RANGES`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from controllers.stepping import GAINS_FOLDER, SteppingGains, load_gains, save_gains
from rl.learning.baselines import stepping_env, stepping_rollouts
from rl.learning.provenance import provenance
from rl.profiles import GaitBand, profile

__all__ = [
    "PUSH",
    "SEARCH_RANGES",
    "TuneResult",
    "band_cost",
    "gains_cost",
    "searched",
    "tune_and_keep",
    "tune_stepping",
]

SEARCH_RANGES: Mapping[str, tuple[float, float]] = {
    "step_time": (0.12, 0.45),
    "min_swing": (0.04, 0.3),
    "double_support": (0.02, 0.25),
    "clearance": (0.005, 0.08),
    "sagittal_offset": (-0.05, 0.12),
    "lateral_offset": (-0.03, 0.08),
    "c_v": (-1.0, 2.5),
    "c_d": (-1.0, 1.5),
    "lateral_c_v": (0.0, 2.5),
    "lateral_c_d": (-1.0, 1.5),
    "stance_knee": (-0.5, 0.05),
    "stance_ankle": (-2.0, 2.0),
    "knee_gain": (5.0, 150.0),
    "knee_damping": (0.0, 5.0),
    "trail_knee": (-1.0, 0.05),
    "push_ankle": (-3.5, 1.0),
    "swing_foot": (-0.3, 0.4),
    "torso_pitch": (-0.4, 0.2),
    "torso_gain": (5.0, 300.0),
    "torso_damping": (0.0, 20.0),
    "swing_gain": (2.0, 100.0),
    "swing_damping": (0.0, 5.0),
    "lateral_shift": (-0.1, 0.3),
    "roll_gain": (5.0, 300.0),
    "roll_damping": (0.0, 20.0),
    "yaw_gain": (0.0, 30.0),
    "yaw_damping": (0.0, 3.0),
}
"""The searched gains and their bounds (`SteppingGains` has their meaning); the lateral ones
only for robots with roll and yaw joints."""
_LATERAL = (
    "lateral_offset",
    "lateral_c_v",
    "lateral_c_d",
    "lateral_shift",
    "roll_gain",
    "roll_damping",
    "yaw_gain",
    "yaw_damping",
)
BAND_WEIGHT = 5.0
"""`band_cost`'s charge (m) per relative miss of a band criterion."""
PUSH = 2.0
"""Impulse (N s) of the pushed starts: the band's robustness is judged under it."""


def band_cost(summary: Mapping[str, Any], band: GaitBand, duration: float) -> float:
    """Lower is better, in metres: minus the mean distance walked (each capped at the band's
    top speed); plus, per band criterion the medians miss, 5 per relative miss (how far outside
    the range, over the range's width, at most 1), so that a walk inside the band beats a
    longer one outside it (a cadence 10 % over the range costs a metre); plus 2 per fall, and
    per whole episode's time lost to falls 5 more than all the band's charges together, so
    that lasting longer counts before walking does and falling never pays."""
    episodes = summary["per_episode"]
    cap = (band.speed[1] if band.speed else 1.0) * duration
    misses = _band_misses(summary, band)
    lost = float(np.mean([1.0 - e["duration"] / duration for e in episodes]))
    cost = -float(np.mean([min(max(e["distance"], -cap), cap) for e in episodes]))
    cost += BAND_WEIGHT * sum(misses)
    cost += 2.0 * summary["falls"] / summary["episodes"]
    return cost + (5.0 + BAND_WEIGHT * len(misses)) * lost


def _band_misses(summary: Mapping[str, Any], band: GaitBand) -> list[float]:
    """Each band criterion's relative miss by the summary's medians, in [0, 1]."""

    def miss(value: float, low: float, high: float) -> float:
        if not math.isfinite(value):
            return 1.0
        width = max(high - low, 1e-3)
        return min(max(low - value, value - high, 0.0) / width, 1.0)

    ranges = [
        ("speed", band.speed),
        ("cadence", band.cadence),
        ("step_length_ratio", band.step_length),
        ("step_width", band.step_width),
        ("interlimb_phase", band.phase),
    ]
    limits = [
        ("flight", None, band.max_flight),
        ("double_support", band.min_double_support, None),
        ("swing_height_ratio", None, band.max_swing_height),
        ("symmetry_index_length", None, band.max_symmetry),
        ("symmetry_index_time", None, band.max_symmetry),
        ("heading_drift", None, band.max_heading_drift),
        ("upright", band.min_upright, None),
    ]
    misses = [miss(summary[key], *bounds) for key, bounds in ranges if bounds is not None]
    for key, low, high in limits:
        if low is not None:
            misses.append(miss(summary[key], low, low + max(abs(low), 0.1)))
        if high is not None:
            misses.append(miss(summary[key], high - max(abs(high), 0.1), high))
    return misses


@dataclass(frozen=True)
class TuneResult:
    """The best gains the search found, their cost, and how the search went."""

    gains: SteppingGains
    cost: float
    start_cost: float
    """The starting gains' cost on the same starts."""
    evaluations: int
    generations: int
    seconds: float
    history: tuple[float, ...]
    """The best cost after each generation."""

    def record(self) -> dict[str, Any]:
        return {
            "cost": self.cost,
            "start_cost": self.start_cost,
            "evaluations": self.evaluations,
            "generations": self.generations,
            "seconds": round(self.seconds, 1),
        }


def searched(robot: str, names: Sequence[str] | None = None) -> tuple[str, ...]:
    """The gains searched for `robot`: all of `SEARCH_RANGES`, without the lateral ones for a
    planar robot (or `names`)."""
    if names is not None:
        unknown = set(names) - set(SEARCH_RANGES)
        if unknown:
            raise ValueError(f"not searchable: {', '.join(sorted(unknown))}")
        return tuple(names)
    planar = robot.endswith("-planar")
    return tuple(n for n in SEARCH_RANGES if not (planar and n in _LATERAL))


def gains_cost(
    env: Any,
    gains: SteppingGains,
    episodes: int,
    seed: int = 0,
    push: float = PUSH,
    action_noise: float = 0.0,
) -> float:
    """`band_cost` of `gains` walked in `env` (`stepping_env`) from `episodes` starts, every
    other one pushed with `push` N s, with `action_noise` on the actions: what the search
    minimises."""
    base = env.unwrapped
    summary = stepping_rollouts(env, gains, episodes, seed, push, True, action_noise)
    return band_cost(summary, profile(base.robot).gait_band, base.episode_duration)


def tune_stepping(
    robot: str,
    start: SteppingGains | None = None,
    generations: int = 40,
    popsize: int = 12,
    episodes: int = 4,
    sigma: float = 0.15,
    seed: int = 0,
    names: Sequence[str] | None = None,
    push: float = PUSH,
    action_noise: float = 0.0,
    progress: Callable[[int, float], None] | None = None,
) -> TuneResult:
    """CMA-ES (module docstring) from `start` (default `SteppingGains()`) over the gains of
    `searched(robot, names)`: `generations` of `popsize` candidates, each judged from
    `episodes` starts, every other one pushed with `push` N s (0: none), with Gaussian noise of
    `action_noise` on every action (a learner's exploration, which the walk must survive to
    guide one).
    `progress(generation, best cost)` after each generation."""
    import cma

    band = profile(robot).gait_band
    if band is None:
        raise ValueError(f"{robot} has no gait band to tune against")
    start = start or SteppingGains()
    keys = searched(robot, names)
    low = np.array([SEARCH_RANGES[k][0] for k in keys])
    width = np.array([SEARCH_RANGES[k][1] for k in keys]) - low
    base = asdict(start)
    x0 = np.clip((np.array([base[k] for k in keys]) - low) / width, 0.0, 1.0)

    def gains_of(x: np.ndarray) -> SteppingGains:
        values = low + width * np.clip(x, 0.0, 1.0)
        return start.replace(**{k: float(v) for k, v in zip(keys, values, strict=True)})

    env = stepping_env(robot)

    def cost_of(gains: SteppingGains) -> float:
        return gains_cost(env, gains, episodes, seed, push, action_noise)

    began = time.monotonic()
    options = {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed + 1, "verbose": -9}
    search = cma.CMAEvolutionStrategy(x0, sigma, options)
    start_cost = cost_of(start)
    best_cost, best_x, history = start_cost, x0, []
    evaluations = 1
    for generation in range(generations):
        candidates = search.ask()
        costs = [cost_of(gains_of(x)) for x in candidates]
        evaluations += len(costs)
        search.tell(candidates, costs)
        k = int(np.argmin(costs))
        if costs[k] < best_cost:
            best_cost, best_x = costs[k], np.array(candidates[k])
        history.append(best_cost)
        if progress is not None:
            progress(generation + 1, best_cost)
    env.close()
    return TuneResult(
        gains_of(best_x) if best_cost < start_cost else start,
        best_cost,
        start_cost,
        evaluations,
        generations,
        time.monotonic() - began,
        tuple(history),
    )


CHECK_EPISODES = 3
"""Starts of the tuned gains' reference walk, which the tests walk again (`distance_3_starts`)."""


def tune_and_keep(
    robot: str,
    command: str,
    folder: Path = GAINS_FOLDER,
    from_kept: bool = True,
    start: Mapping[str, float] | None = None,
    evaluate: int = 20,
    **search: Any,
) -> dict[str, Any]:
    """`tune_stepping` from the kept gains of `robot` (or the defaults), changed by `start`
    (gain name -> value), then the result
    walked from `evaluate` starts, unpushed and pushed: if it costs less than the kept gains
    on the search's own starts, it is kept in `folder` with `command` (after the `stages`, the
    commands that tuned the gains it started from), the commit, the search's figures and the
    reference walk; returns all that and whether it was kept."""
    commit = provenance()["commit"]  # the code that tuned, before the result is written
    kept_gains, stages = None, []
    if from_kept and (folder / f"{robot}.json").exists():
        kept_gains = load_gains(robot, folder)
        previous = json.loads((folder / f"{robot}.json").read_text())
        stages = [*previous.get("stages", []), previous["command"]]
    begin = (kept_gains or SteppingGains()).replace(**dict(start or {}))
    result = tune_stepping(robot, begin, **search)
    env = stepping_env(robot)
    try:
        rival = math.inf
        if kept_gains is not None:  # judged on the search's own starts
            rival = gains_cost(
                env,
                kept_gains,
                search.get("episodes", 4),
                search.get("seed", 0),
                search.get("push", PUSH),
                search.get("action_noise", 0.0),
            )
        check = stepping_rollouts(env, result.gains, CHECK_EPISODES)
        walk = stepping_rollouts(env, result.gains, evaluate)
        pushed = stepping_rollouts(env, result.gains, evaluate, push=PUSH)
    finally:
        env.close()
    better = result.cost < rival
    record = {
        "command": command,
        "stages": stages,
        "commit": commit,
        "search": {**result.record(), "kept_cost": rival if kept_gains is not None else None},
        "distance_3_starts": check["distance"],
        "walk": _headline(walk),
        "pushed": _headline(pushed),
    }
    if better:
        save_gains(robot, result.gains, record, folder)
    return {"robot": robot, "kept": better, "gains": asdict(result.gains), **record}


def _headline(summary: Mapping[str, Any]) -> dict[str, Any]:
    keys = ("distance", "speed", "cadence", "step_length_ratio", "double_support", "flight")
    return {
        "episodes": summary["episodes"],
        "falls": summary["falls"],
        "success_rate": summary["success_rate"],
        **{key: summary[key] for key in keys},
        "in_band": summary.get("in_band"),
        "failed": summary.get("failed"),
    }
