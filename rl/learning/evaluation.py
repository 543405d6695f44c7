"""Rollouts of a policy from many perturbed starts, and the figures a gait is judged by.

A rollout records, beside the return, every heel strike (time, landing leg, where the foot
landed; a touchdown after a swing of at least `MIN_SWING`), the control steps with both feet on
the ground, and the mechanical work of the actuators. Per episode that gives (`gait_figures`):

| figure               | what                                             | source                 |
| -------------------- | ------------------------------------------------ | ---------------------- |
| `distance`, `speed`  | stance-foot travel (m) in the episode, over time |                        |
| `cadence`            | heel strikes per second                          | Badaly & Adolph 2008   |
| `step_length`        | mean distance between consecutive landings (m)   | Badaly & Adolph 2008   |
| `step_length_ratio`  | step length over leg length                      | Dusing & Thorpe 2007   |
| `froude`             | v^2 / (g L): dynamic similarity of walks         | Alexander 1989         |
| `double_support`     | share of time with both feet on the ground       | Sutherland et al. 1980 |
| `flight`             | share of time with neither foot on the ground    |                        |
| `swing_height`       | median over swings of the sole's highest point   |                        |
|                      | above the ground (m; `_ratio`: in leg lengths)   |                        |
| `interlimb_phase`    | when the right foot lands in the left's stride   | Clark et al. 1988      |
|                      | (0.5: the feet take turns; 0: a two-footed hop)  |                        |
| `symmetry_index_*`   | 2 abs(L - R) / (L + R) of step length and time,  | Robinson et al. 1987   |
|                      | and (3D) of the feet's lateral distance from the |                        |
|                      | pelvis at landing (`_lateral`)                   |                        |
| `step_period_cv`     | std / mean of the step period                    | Hausdorff 2005         |
| `step_width`         | mean lateral distance of consecutive landings (m)| Dusing & Thorpe 2007   |
| `heading_drift`      | abs of the pelvis's yaw change (rad)             |                        |
| `upright`            | share of time with the pelvis (the torso is fixed|                        |
|                      | to it) within UPRIGHT_TILT of the vertical       |                        |
| `cost_of_transport`  | actuator work / (m g d)                          | Tucker 1975            |
| `success`            | 10 s without a fall, at least the band's distance|                        |
| `reward_rates`       | each weighted reward term's pay per second       |                        |

`summarise` gives their medians over the episodes and, with a robot's gait band
(`rl.profiles.GaitBand`), the verdict: which criteria the median episode fails.
`evaluate_seeds` does so for each seed of a batch and describes the seeds' medians as a
distribution (`rl.learning.seed_stats.describe`), since one seed's result is not a claim.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from controllers.assistance import Push
from controllers.parent import body_properties
from rl.learning.config import TrainConfig, env_description, make_env
from rl.learning.run_dir import RunDir
from rl.learning.seed_stats import describe
from rl.profiles import GaitBand
from toolbox.errors import GuidewalkError
from toolbox.gait_metrics import Touchdown, cost_of_transport, interlimb_phase, step_metrics

__all__ = [
    "MIN_SWING",
    "Candidates",
    "Policy",
    "Rollout",
    "band_verdict",
    "body_mass",
    "episode_return",
    "evaluate_policy",
    "evaluate_run",
    "evaluate_seeds",
    "evaluation_summary",
    "gait_figures",
    "progress_columns",
    "rollout",
    "selection_rank",
    "summarise",
]

Policy = Callable[[np.ndarray], np.ndarray]
"""Observation -> action in [-1, 1] (deterministic for evaluation)."""

PUSH_WINDOW = (2.0, 8.0)
"""When (s) `evaluate_policy`'s push comes, drawn uniformly per episode."""
MIN_SWING = 0.05
"""Shortest swing (s) after which a touchdown counts as a heel strike. A trailing foot that
scuffs in double support, off the ground for a control step or two, lands behind the stance
foot and takes the stance, which the other foot takes back a step later: two touchdowns for a
step not taken, one of them backwards (measured on infant policies: 0-9 of 20-30 touchdowns
in 10 s, taking an episode's step-length symmetry index from 0.25 to 1.10). A toddler's
swing lasts about 0.3 s."""
UPRIGHT_TILT = 0.3
"""Tilt (rad) of the pelvis's z axis from the world's within which the torso counts as upright."""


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
    double_support: float = 0.0
    """Share of control steps that ended with both feet on the ground."""
    flight: float = 0.0
    """Share of control steps that ended with neither foot on the ground."""
    swing_peaks: list[float] = field(default_factory=list)
    """Each finished swing's highest sole height above the ground (m), at its landing."""
    landings: tuple[list[float], list[float]] = field(default_factory=lambda: ([], []))
    """Each foot's (left, right) landing times (s): the control steps its contact began."""
    heading_drift: float = 0.0
    """abs of the pelvis's yaw change over the episode, unwrapped (rad)."""
    upright: float = 0.0
    """Share of control steps that ended with the pelvis tilted less than UPRIGHT_TILT."""
    reward_terms: dict[str, float] = field(default_factory=dict)
    """Each weighted term's contribution to the return (`rl.envs.reward_terms`): what the
    learner was paid for, which the gait figures alone do not show."""

    @property
    def mean_speed(self) -> float:
        return self.distance / self.duration if self.duration > 0 else 0.0


def rollout(
    env: gym.Env,
    policy: Policy,
    seed: int | None = None,
    observe: Callable[[dict[str, Any]], None] | None = None,
) -> Rollout:
    """Run one episode of `policy` in `env` (a guidewalk walking environment). `observe`, if
    given, is called with the reset's info and then with every step's, the environment in the
    state that info describes: the one episode loop that a recording (`rl.faces.replay`) shares
    with the figures."""
    base = env.unwrapped
    obs, info = env.reset(seed=seed)
    if observe is not None:
        observe(info)
    result = Rollout()
    done = False
    steps = both = airborne = upright = 0
    contacts = base.gait.contacts
    peaks = [0.0, 0.0]
    yaw, turned = base.body_state().heading, 0.0
    cos_upright = math.cos(UPRIGHT_TILT)
    terms = {name: 0.0 for name, weight in base.reward_weights.items() if weight}
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if observe is not None:
            observe(info)
        result.episode_return += float(reward)
        for name in terms:
            terms[name] += info[f"reward_{name}"]
        data = base.data
        result.work += float(np.abs(data.actuator_force * data.actuator_velocity).sum()) * base.dt
        steps += 1
        previous, contacts = contacts, base.gait.contacts
        both += all(contacts)
        airborne += info["flight"]  # the env's flag: the pinned compass's feet have no contacts
        for leg in (0, 1):
            if contacts[leg] and not previous[leg]:
                result.landings[leg].append(float(data.time))
                if contacts[1 - leg]:  # a swing ends, not a flight
                    result.swing_peaks.append(peaks[leg])
            if contacts[leg]:
                peaks[leg] = 0.0
            else:
                peaks[leg] = max(peaks[leg], base.gait.foot_position(leg)[2])
        pelvis = base.body_state()
        upright += pelvis.rotation[2, 2] > cos_upright
        turned += math.remainder(pelvis.heading - yaw, math.tau)
        yaw = pelvis.heading
        if info["touchdown"] and info["swing_time"] >= MIN_SWING:
            stance = info["stance"]
            foot_x, foot_y, _ = base.gait.foot_position(stance)
            result.touchdowns.append(
                Touchdown(float(data.time), int(stance), foot_x, foot_y, float(pelvis.position[1]))
            )
        done = terminated or truncated
    result.fell = bool(terminated)
    result.unstable = bool(info.get("unstable", False))
    result.distance = float(info["distance"])
    result.duration = float(info["episode_time"])
    result.cycle_adherence = float(info["cycle_adherence"])
    result.double_support = both / steps
    result.flight = airborne / steps
    result.heading_drift = abs(turned)
    result.upright = upright / steps
    result.reward_terms = terms
    return result


def episode_return(env: gym.Env, policy: Policy, seed: int | None = None) -> float:
    """The return of one episode of `policy` in `env`, as `rollout` gives it, without the
    figures `rollout` records on the way (a curriculum's trial needs no more)."""
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += float(reward)
        done = terminated or truncated
    return total


def evaluate_policy(
    env: gym.Env, policy: Policy, episodes: int = 1, seed: int = 0, push: float = 0.0
) -> list[Rollout]:
    """`episodes` rollouts with seeds seed, seed + 1, ... (the environment's start noise makes
    each start different). With `push` > 0, episode k is pushed at the pelvis with an impulse
    of `push` N s, forward for even k and backward for odd k, at a time drawn uniformly in
    PUSH_WINDOW; the environment must be unassisted."""
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    if not (math.isfinite(push) and push >= 0.0):
        raise ValueError(f"push must be an impulse >= 0 (N s), got {push}")
    base = env.unwrapped
    results = []
    for k in range(episodes):
        if push > 0.0:
            time = np.random.default_rng(seed + k).uniform(*PUSH_WINDOW)
            base.set_assistance(Push(push if k % 2 == 0 else -push, time, base.dt))
        results.append(rollout(env, policy, seed + k))
    if push > 0.0:
        base.set_assistance(None)
    return results


def gait_figures(
    result: Rollout,
    mass: float,
    leg_length: float | None,
    min_distance: float = 1.0,
    full_duration: float | None = None,
    gravity: float = 9.81,
) -> dict[str, Any]:
    """One episode's figures (module docstring); ratios to the leg length are NaN without
    one."""
    metrics = step_metrics(result.touchdowns)
    lengths = np.diff([t.foot_x for t in result.touchdowns])
    step_length = float(lengths.mean()) if lengths.size else math.nan
    speed = result.mean_speed
    leg = leg_length if leg_length else math.nan
    swing_height = float(np.median(result.swing_peaks)) if result.swing_peaks else math.nan
    lasted = full_duration is None or result.duration >= full_duration - 1e-9
    return {
        "fell": result.fell,
        "duration": result.duration,
        "distance": result.distance,
        "speed": speed,
        "steps": len(result.touchdowns),
        "cadence": len(result.touchdowns) / result.duration if result.duration else 0.0,
        "step_length": step_length,
        "step_length_ratio": step_length / leg,
        "froude": speed * speed / (gravity * leg),
        "double_support": result.double_support,
        "flight": result.flight,
        "swing_height": swing_height,
        "swing_height_ratio": swing_height / leg,
        "interlimb_phase": interlimb_phase(*result.landings),
        "symmetry_index_length": metrics["symmetry_index_length"],
        "symmetry_index_time": metrics["symmetry_index_time"],
        "step_period_cv": metrics["step_period_cv"],
        "step_width": metrics["step_width"],
        "symmetry_index_lateral": metrics["symmetry_index_lateral"],
        "heading_drift": result.heading_drift,
        "upright": result.upright,
        "cycle_adherence": result.cycle_adherence,
        "cost_of_transport": cost_of_transport(result.work, mass, result.distance, gravity),
        "return": result.episode_return,
        "success": bool(not result.fell and lasted and result.distance >= min_distance),
        "reward_rates": {
            name: total / result.duration if result.duration else 0.0
            for name, total in result.reward_terms.items()
        },
    }


MEDIANS = (
    "distance",
    "speed",
    "cadence",
    "step_length",
    "step_length_ratio",
    "froude",
    "double_support",
    "flight",
    "swing_height",
    "swing_height_ratio",
    "interlimb_phase",
    "symmetry_index_length",
    "symmetry_index_time",
    "step_period_cv",
    "step_width",
    "symmetry_index_lateral",
    "heading_drift",
    "upright",
    "cycle_adherence",
    "cost_of_transport",
    "return",
)


def summarise(
    rollouts: Sequence[Rollout],
    mass: float,
    band: GaitBand | None = None,
    full_duration: float | None = None,
) -> dict[str, Any]:
    """Medians over the episodes of `gait_figures`, the falls, the success rate, each
    episode's figures and, with `band`, the verdict (`band_verdict`)."""
    leg = band.leg_length if band else None
    min_distance = band.min_distance if band else 1.0
    episodes = [gait_figures(r, mass, leg, min_distance, full_duration) for r in rollouts]
    summary: dict[str, Any] = {
        "episodes": len(rollouts),
        "falls": int(sum(r.fell for r in rollouts)),
        "unstable": int(sum(r.unstable for r in rollouts)),
        "success_rate": float(np.mean([e["success"] for e in episodes])),
    }
    for key in MEDIANS:
        values = np.array([e[key] for e in episodes], dtype=float)
        finite = values[np.isfinite(values)]
        summary[key] = float(np.median(finite)) if finite.size else math.nan
    summary["distance_10s"] = summary["distance"]  # the learning curve's name
    summary["reward_rates"] = {
        name: float(np.median([e["reward_rates"][name] for e in episodes]))
        for name in (episodes[0]["reward_rates"] if episodes else ())
    }
    if band is not None:
        summary.update(band_verdict(summary, band))
    summary["per_episode"] = episodes
    return summary


class Candidates:
    """The policies of the best iterations' evaluations, for a final selection. Ranked on a
    few starts, the best of a hundred evaluations is the luckiest as much as the best, so the
    `top` best are evaluated again from more starts when training ends, and the best of those
    is kept. Each is held as `state`, whatever the learner snapshots (guidewalk's agent state,
    SB3's policy parameters)."""

    def __init__(self, top: int, kept: Sequence[Mapping[str, Any]] = ()) -> None:
        self.top = top
        self.kept = [{**c, "rank": tuple(c["rank"])} for c in kept]

    def offer(self, rank: tuple[float, ...], step: int, snapshot: Callable[[], Any]) -> None:
        """Keep the policy at `step` (its `snapshot()`, taken only then) if its rank is among
        the `top` best so far and not a fall from every start; a later step wins a tie."""
        if not self.top or rank == (-math.inf,):
            return
        if len(self.kept) == self.top and (rank, step) <= _rank_step(self.kept[-1]):
            return
        self.kept.append({"rank": rank, "step": step, "state": snapshot()})
        self.kept = sorted(self.kept, key=_rank_step, reverse=True)[: self.top]

    def select(self, evaluate: Callable[[Any], dict[str, Any]]) -> tuple[Any, list[dict]] | None:
        """`evaluate(state)` (a `summarise` result) of each kept policy: the state of the best
        by `selection_rank` (the later step on a tie) and a record of each, the chosen one
        marked (selection.json; a rank of None: fell from every start); None if none is
        kept."""
        chosen, records = None, []
        for candidate in self.kept:
            again = evaluate(candidate["state"])
            rank = selection_rank(again)
            records.append(
                {
                    "step": candidate["step"],
                    "iteration_rank": list(candidate["rank"]),
                    "rank": None if rank == (-math.inf,) else list(rank),  # JSON has no -inf
                    "success_rate": again["success_rate"],
                    "distance_10s": again["distance_10s"],
                    "failed": again.get("failed", []),
                }
            )
            if chosen is None or (rank, candidate["step"]) > chosen[0]:
                chosen = ((rank, candidate["step"]), candidate["state"], records[-1])
        if chosen is None:
            return None
        chosen[2]["chosen"] = True
        return chosen[1], records

    def state_dict(self) -> list[dict[str, Any]]:
        """The kept policies as plain data and the learner's tensors (a checkpoint's)."""
        return [{**c, "rank": [float(v) for v in c["rank"]]} for c in self.kept]


def _rank_step(candidate: Mapping[str, Any]) -> tuple[tuple[float, ...], int]:
    return candidate["rank"], candidate["step"]


def progress_columns(summary: dict[str, Any]) -> dict[str, Any]:
    """An iteration's evaluation as progress.csv's columns; eval_band_failed counts the gait
    band's criteria it fails (0: in the band; empty for a robot without a band)."""
    return {
        "eval_return": summary["return"],
        "eval_distance": summary["distance_10s"],
        "eval_fell": summary["falls"],
        "eval_success": summary["success_rate"],
        "eval_band_failed": len(summary["failed"]) if "failed" in summary else "",
    }


def selection_rank(summary: dict[str, Any]) -> tuple[float, ...]:
    """How a `summarise` result ranks for keeping a best policy: inside the gait band first
    (the gait is the product; the band asks for its success rate too), then the success rate,
    whether the median walk goes forward, the band's criteria met (none without a band) and
    the median distance; a policy that falls from every start ranks below all others.

    Forward before the criteria: a policy that walks backwards without a fall meets more of
    them than one that falls walking forward (the backward walk's figures are a gait's, the
    falls' are NaN), and was kept as an infant's best (p+for, seed 3, infant_planar.md)."""
    if summary["falls"] == summary["episodes"]:
        return (-math.inf,)
    return (
        float(summary.get("in_band", False)),
        summary["success_rate"],
        float(summary["distance_10s"] > 0),
        -len(summary.get("failed", ())),
        summary["distance_10s"],
    )


def band_verdict(summary: dict[str, Any], band: GaitBand) -> dict[str, Any]:
    """Which of the band's criteria the medians of `summary` fail: {"in_band": bool,
    "failed": [names]}; a NaN figure fails its criterion."""
    failed = []
    for name, key in (
        ("speed", "speed"),
        ("cadence", "cadence"),
        ("step_length", "step_length_ratio"),
        ("step_period", "step_period"),
    ):
        bounds = getattr(band, name)
        if bounds is None:
            continue
        cadence = summary["cadence"]
        period = 1.0 / cadence if cadence > 0 else math.inf
        value = summary[key] if key != "step_period" else period
        if not (bounds[0] <= value <= bounds[1]):  # NaN fails
            failed.append(name)
    if band.step_width is not None:
        low, high = band.step_width
        if not low <= summary["step_width"] <= high:
            failed.append("step_width")
    if band.phase is not None:
        low, high = band.phase
        if not low <= summary["interlimb_phase"] <= high:
            failed.append("phase")
    if band.max_flight is not None and not summary["flight"] <= band.max_flight:
        failed.append("flight")
    if (
        band.min_double_support is not None
        and not summary["double_support"] >= band.min_double_support
    ):
        failed.append("double_support")
    if (
        band.max_swing_height is not None
        and not summary["swing_height_ratio"] <= band.max_swing_height
    ):
        failed.append("swing_height")
    if band.max_symmetry is not None:
        symmetric = ["symmetry_index_length", "symmetry_index_time"]
        if band.step_width is not None:
            symmetric.append("symmetry_index_lateral")
        for key in symmetric:
            if not summary[key] <= band.max_symmetry:
                failed.append(key.removeprefix("symmetry_index_") + "_symmetry")
    if (
        band.max_heading_drift is not None
        and not summary["heading_drift"] <= band.max_heading_drift
    ):
        failed.append("heading_drift")
    if band.min_upright is not None and not summary["upright"] >= band.min_upright:
        failed.append("upright")
    if not summary["success_rate"] >= band.min_success:
        failed.append("success")
    return {"in_band": not failed, "failed": failed}


def evaluate_run(
    out: str | Path, episodes: int = 20, seed: int = 0, best: bool = False, push: float = 0.0
) -> dict[str, Any]:
    """Unassisted deterministic rollouts of a run's final (or best) policy from `episodes`
    perturbed starts (the profile's evaluation start noise), pushed if `push` > 0: the medians,
    the verdict against the robot's gait band, and every episode's figures."""
    agent, config = RunDir(out).load_policy(best=best)
    env = make_evaluation_env(config)
    try:
        policy = lambda obs: agent.predict(obs)[0]  # noqa: E731
        summary = evaluation_summary(
            config, env, policy, episodes, seed, body_mass(config.robot, env), push
        )
    finally:
        env.close()
    return {
        "run": str(out),
        "robot": config.robot,
        "reward": config.reward,
        "parent": config.parent,
        "policy": RunDir(out).policy_path(best).name,
        "push": push,
        **summary,
    }


def evaluation_summary(
    config: TrainConfig,
    env: gym.Env,
    policy: Policy,
    episodes: int,
    seed: int,
    mass: float,
    push: float = 0.0,
) -> dict[str, Any]:
    """`summarise` of `evaluate_policy`'s rollouts of `policy` on `env`, a run's evaluation
    environment, against the robot's gait band: what a run's evaluations record."""
    rollouts = evaluate_policy(env, policy, episodes, seed, push)
    band = config.profile().gait_band
    return summarise(rollouts, mass, band, env.unwrapped.episode_duration)


def body_mass(robot: str, env: gym.Env) -> float:
    """The mass (kg) of `robot`'s body as `env` simulates it, for the cost of transport."""
    return body_properties(robot, env_description(env)).mass


SEED_FIGURES = ("success_rate", "falls", *MEDIANS)
"""The figures of each seed's evaluation that `evaluate_seeds` describes over the seeds."""


def evaluate_seeds(
    out: str | Path,
    episodes: int = 20,
    seed: int = 0,
    best: bool = False,
    push: float = 0.0,
    progress: Callable[[str], None] | None = None,
    seeds: Sequence[int] | None = None,
) -> dict[str, Any]:
    """`evaluate_run` of every seed's run in `out` (a folder of `guidewalk train --seeds`;
    of `seeds` only, if given), from the same starts, and each figure of `SEED_FIGURES` over
    the seeds: median, interquartile range and bootstrap interval. `in_band` counts the seeds
    in the gait band and `failed` how many seeds fail each criterion. With `best`, a seed none
    of whose evaluations kept a best policy (each fell from every start) is judged by its
    final one, not left out: leaving out the seeds that never walked would flatter the
    median."""
    runs = RunDir.seed_runs(out)
    if seeds is not None:
        missing = sorted(set(seeds) - set(runs))
        if missing:
            raise GuidewalkError(f"{out} holds no run of seed {', '.join(map(str, missing))}")
        runs = {s: run for s, run in runs.items() if s in seeds}
    if not runs:
        raise GuidewalkError(f"{out} holds neither a run nor seed<S>/ folders of runs")
    results = {}
    for k, (s, run) in enumerate(runs.items()):
        if progress is not None:
            progress(f"seed {s} ({k + 1} of {len(runs)})")
        kept = best and run.policy_path(best=True).exists()
        results[s] = evaluate_run(run.path, episodes, seed, kept, push)
    first = next(iter(results.values()))
    failed: dict[str, int] = {}
    for result in results.values():
        for name in result.get("failed", ()):
            failed[name] = failed.get(name, 0) + 1
    return {
        "run": str(out),
        "robot": first["robot"],
        "policy": RunDir(out).policy_path(best).name,
        "episodes": episodes,
        "push": push,
        "seeds": {str(s): result for s, result in results.items()},
        "across_seeds": {
            key: describe([result[key] for result in results.values()]) for key in SEED_FIGURES
        },
        "in_band": sum(bool(result.get("in_band")) for result in results.values()),
        "failed": dict(sorted(failed.items(), key=lambda item: -item[1])),
    }


def make_evaluation_env(config: TrainConfig) -> gym.Env:
    """The unassisted environment of a run with the profile's evaluation start noise."""
    return make_env(config, reset_noise_scale=config.profile().eval_reset_noise)
