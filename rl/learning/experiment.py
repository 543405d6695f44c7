"""The paper's four-model experiment: parent system or not, orthant or forward reward.

p+or (parent + orthant reward), or, p+for and for are each trained over several seeds; by default
each model's seeds train together in one batch (`train_seeds`), and the batches are farmed out to
a local process pool (default) or to Ray, one task each (or, without `batch`, one per run). The
table gives, per model, the steps until the unassisted policy first walks `threshold` metres in
10 s, the seeds whose best policy is in the gait band, and that policy's unassisted figures, as
median, interquartile range and bootstrap 95 % interval over seeds, with Mann-Whitney U tests of
p+or against the others; the figure is the median learning curves with bootstrap bands (the
paper's Fig. 5). `sb3`, `sac` and `crossq` add what a user would pick instead as further rows:
Stable-Baselines3's TD3 and SAC and sb3-contrib's CrossQ on Model_or's environment and reward,
without a parent (`rl.learning.sb3_baseline`), one process or task per seed. `g+or` starts from
the stepping controller, cloned (`rl.learning.cloning`), and fine-tunes it on Model_or's reward
without a parent; `gb+or` blends the controller's actions into the learner's and withdraws them
as the pelvis forces are, and `gi+or` pays the learner's closeness to them instead
(`rl.learning.guide`). For a robot with tuned stepping gains, the
table ends with the controller's own row (`CONTROLLER`): the model-based walker that g+or starts
from and has to improve on, judged from the same starts as every seed's best policy.
"""

from __future__ import annotations

import csv
import functools
import json
import math
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from controllers.stepping import tuned_robots
from rl.learning.baselines import stepping_rollouts
from rl.learning.config import TrainConfig
from rl.learning.evaluation import evaluate_seeds, make_evaluation_env
from rl.learning.run_dir import RunDir
from rl.learning.sb3_baseline import ALGORITHMS, sb3_config, train_sb3
from rl.learning.seed_stats import bootstrap_median, describe, mann_whitney
from rl.learning.trainer import train_seeds
from rl.profiles import profile
from toolbox.errors import GuidewalkError
from toolbox.plots import point_markers

__all__ = [
    "BASELINES",
    "BASELINE_ALGORITHMS",
    "CONTROLLER",
    "IMITATION",
    "MODELS",
    "PAPER_MODELS",
    "ExperimentJobsError",
    "ExperimentResumeError",
    "LearningCurve",
    "controller_summary",
    "plot_learning_curves",
    "run_experiment",
    "summarise_experiment",
]

IMITATION = 0.2
"""Model gi+or's imitation weight: the most it pays a step, about what the 3D profile's reward
pays a step of the controller's walk (a walking episode's return, about 85, over its 500 steps),
so that copying the teacher and walking count alike while the help lasts."""
MODELS: dict[str, dict[str, Any]] = {
    "p+or": {"parent": "tuned", "reward": "or"},
    "or": {"parent": "none", "reward": "or"},
    "p+for": {"parent": "tuned", "reward": "for"},
    "for": {"parent": "none", "reward": "for"},
    "g+or": {"parent": "none", "reward": "or", "init": "stepping"},
    "gb+or": {"parent": "stepping", "reward": "or"},
    "gi+or": {"parent": "stepping", "reward": "or", "imitation": IMITATION},
}
"""The paper's models: Model_p+or is the guide model, the other three its controls. The robots
with stepping gains have three more: g+or starts from the stepping controller's clone, gb+or is
guided by the controller's actions blended into its own (docs/experiments/infant_3d.md,
"Fine-tuning the clone"), gi+or is paid for its closeness to them (`rl.learning.guide`)."""
PAPER_MODELS = ("p+or", "or", "p+for", "for")
"""The models an experiment runs unless told which: the paper's four."""
BASELINE_ALGORITHMS: dict[str, str] = {"sb3": "td3", "sac": "sac", "crossq": "crossq"}
"""The algorithm (a key of `rl.learning.sb3_baseline.ALGORITHMS`) each of `BASELINES` trains:
sb3 is Stable-Baselines3's TD3, sac its SAC, crossq sb3-contrib's CrossQ."""
BASELINES: dict[str, dict[str, str]] = {
    model: {"parent": "none", "reward": "or"} for model in BASELINE_ALGORITHMS
}
"""Models of other learners, run on the same environment, reward, budget and evaluation."""


TABLE_METRICS = (
    "success_rate",
    "distance_10s",
    "speed",
    "cadence",
    "step_length_ratio",
    "interlimb_phase",
    "falls",
    "cycle_adherence",
    "symmetry_index_length",
    "symmetry_index_time",
    "step_period_cv",
    "cost_of_transport",
)


def _run_seeds(
    config: TrainConfig,
    seeds: Sequence[int],
    out: str,
    overwrite: bool = False,
    resume: bool = False,
    algorithm: str | None = None,
    push: float = 0.0,
) -> dict[int, dict[str, Any]]:
    """One job: a model's `seeds` trained in out/seed<S> (guidewalk's learner as one batch,
    `train_seeds`; with `algorithm`, that SB3 algorithm's `train_sb3` one seed after another,
    and held runs, finished, are not trained again), and each seed's best policy evaluated (its
    final one where none was kept), with `push` > 0 again from the same starts pushed (`PUSHED`
    figures). Module level, so that process pools and Ray can pickle it."""
    if algorithm is None:
        train_seeds(config, seeds, out, resume=resume, progress=False, overwrite=overwrite)
    elif not resume:
        for seed in seeds:
            folder = RunDir.seed_folder(out, seed)
            train_sb3(replace(config, seed=seed), folder, algorithm, overwrite)
    evaluation = evaluate_seeds(out, EVALUATION_STARTS, best=True, seeds=seeds)
    results = {
        int(seed): {**result, "in_band": float(result.get("in_band", False))}
        for seed, result in evaluation["seeds"].items()
    }
    if push > 0.0:
        pushed = evaluate_seeds(out, EVALUATION_STARTS, best=True, seeds=seeds, push=push)
        for seed, result in pushed["seeds"].items():
            results[int(seed)].update(_pushed(result))
    return results


PUSHED = ("pushed_success_rate", "pushed_in_band")
"""The figures of a pushed evaluation (`run_experiment`'s `push`) that the table adds: the share
of the starts without a fall, and whether the policy is in the gait band, pushed."""


def _pushed(result: dict[str, Any]) -> dict[str, float]:
    """`PUSHED` of a pushed evaluation's `summarise`."""
    return {
        "pushed_success_rate": float(result["success_rate"]),
        "pushed_in_band": float(result.get("in_band", False)),
    }


CONTROLLER = "controller"
"""The table's row of the robot's stepping controller (no seeds: it does not learn)."""


def controller_summary(config: TrainConfig, push: float = 0.0) -> dict[str, Any] | None:
    """The stepping controller's `summarise` from the models' `EVALUATION_STARTS` starts, in
    the evaluation environment of `config`'s runs, with `push` > 0 its `PUSHED` figures from
    the same starts pushed; None for a robot without tuned gains."""
    if config.robot not in tuned_robots():
        return None
    env = make_evaluation_env(config)
    try:
        summary = stepping_rollouts(env, episodes=EVALUATION_STARTS)
        if push > 0.0:
            summary |= _pushed(stepping_rollouts(env, episodes=EVALUATION_STARTS, push=push))
        return summary
    finally:
        env.close()


EVALUATION_STARTS = 20
"""Perturbed starts each run's best policy is evaluated from for the table: those of `guidewalk
evaluate DIR --best` (its default start seed), the same for every model and seed, so that the
table's figures are what `evaluate` prints and the models are compared on common starts."""


RESUMABLE = ("steps", "select_top", "init_sha256")
"""Fields in which a held run may differ from the experiment's: a resume extends the budget,
the final selection happens when a run ends (a finished run keeps its best policy), and a run
that starts from a policy records that policy's SHA-256 when it starts (g+or's: its gains')."""


class ExperimentResumeError(ValueError):
    """Runs in an experiment's folder that `resume` cannot continue."""


class ExperimentJobsError(GuidewalkError):
    """Jobs of an experiment that raised, after the others finished (their runs kept)."""


def _held(
    config: TrainConfig, seeds: Sequence[int], out: Path, learner: str | None = None
) -> tuple[int, ...]:
    """Those of `seeds` whose runs the folder `out` holds, to continue (the others train
    afresh); ExperimentResumeError for a held run of another learner than `learner` (what
    config.json says: None for guidewalk's), or whose configuration is not `config` with its
    seed (but for `RESUMABLE` fields)."""
    held = []
    for seed in seeds:
        folder = RunDir(RunDir.seed_folder(out, seed))
        if not folder.holds_run():
            continue
        if folder.is_sb3() and not folder.policy_path().exists():
            raise ExperimentResumeError(
                f"{folder.path} holds an unfinished SB3 run, which cannot resume; "
                "move it away or use --overwrite"
            )
        if folder.learner() != learner:
            raise ExperimentResumeError(
                f"{folder.path} holds a run of another learner ({folder.learner() or 'guidewalk'}"
                f", not {learner or 'guidewalk'}); move it away or use --overwrite"
            )
        wanted = replace(config, seed=seed).resolved().to_dict()
        stored = TrainConfig.from_dict(folder.read_config()).to_dict()
        differ = sorted(k for k in wanted if k not in RESUMABLE and wanted[k] != stored.get(k))
        if differ:
            raise ExperimentResumeError(
                f"{folder.path} holds a run of another configuration (differs in "
                f"{', '.join(differ)}); move it away or use --overwrite"
            )
        held.append(seed)
    return tuple(held)


def run_experiment(
    base: TrainConfig,
    seeds: int,
    out: str | Path,
    models: Sequence[str] = PAPER_MODELS,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    threshold: float | None = None,
    progress: Callable[[str], None] | None = None,
    overwrite: bool = False,
    batch: bool = True,
    resume: bool = False,
    push: float = 0.0,
) -> dict[str, Any]:
    """Train every model with seeds 0..seeds-1 and summarise.

    Parameters
    ----------
    base
        Everything but the model's parent and reward and the seed (robot, steps, schedule...).
    backend
        "local": a process pool of `workers` (default: the machine's cores); "ray": Ray tasks on
        the cluster at `address` (None starts a local Ray instance).
    overwrite
        Replace runs that the folders already hold; without it, RunExistsError before any
        training starts.
    batch
        Train each model's seeds together, one process or Ray task per model (`train_seeds`);
        False: one per run.
    resume
        Continue the runs that the folders hold, from their checkpoints to `base.steps` (a
        finished run is only evaluated again), and train the rest: an interrupted experiment
        goes on, and a model's runs made earlier with the same configuration (`guidewalk train
        --seeds`) join it, be they all its seeds or some (a 5-seed experiment grows to 10).
        ExperimentResumeError, before anything trains, for a held run of another
        configuration.
    push
        With push > 0 (N s), each seed's best policy, and the stepping controller, are also
        judged from the same starts pushed so (`guidewalk evaluate --push`): the table's
        `PUSHED` columns.

    Raises
    ------
    ExperimentJobsError
        When jobs raised: once every job has ended, naming each failed one; the runs of the
        others stay in their folders, for `resume`.
    """
    if seeds < 1:
        raise ValueError(f"seeds must be at least 1, got {seeds}")
    if resume and overwrite:
        raise ValueError("resume continues the runs that overwrite would replace: choose one")
    known = {**MODELS, **BASELINES}
    unknown = sorted(set(models) - set(known))
    if unknown:
        raise ValueError(f"unknown model(s) {', '.join(unknown)}; choose from {', '.join(known)}")
    for model in models:  # a missing library refuses before anything trains
        if model in BASELINE_ALGORITHMS:
            algorithm = ALGORITHMS[BASELINE_ALGORITHMS[model]]
            if not algorithm.installed():
                raise ValueError(
                    f"--models {model} trains {algorithm.title}, which needs {algorithm.package}:"
                    f" pip install {algorithm.package}"
                )
    make_evaluation_env(base).close()  # a robot that cannot be built fails here, folders unmade
    out = Path(out)
    jobs = []
    for model in models:
        config, folder = replace(base, **known[model]), out / model
        algorithm = BASELINE_ALGORITHMS.get(model)
        learner = ALGORITHMS[algorithm].learner if algorithm else None
        config = sb3_config(config, algorithm) if algorithm else config  # as config.json says
        together = batch and not algorithm  # SB3 trains one learner at a time
        for group in [tuple(range(seeds))] if together else [(seed,) for seed in range(seeds)]:
            held = _held(config, group, folder, learner) if resume else ()
            fresh = tuple(seed for seed in group if seed not in held)
            for part, resumed in ((held, True), (fresh, False)):
                if part:
                    jobs.append((model, part, config, str(folder), resumed, algorithm))
    if not overwrite:  # refuses a folder that holds a run, before anything trains
        RunDir.create_all(
            RunDir.seed_folder(path, seed)
            for _, group, _, path, held, _ in jobs
            if not held
            for seed in group
        )
    results = _dispatch(jobs, backend, workers, address, progress, overwrite, push)
    controller = controller_summary(base, push)
    return summarise_experiment(out, models, seeds, base.robot, threshold, results, controller)


def _dispatch(
    jobs, backend, workers, address, progress, overwrite, push
) -> dict[tuple[str, int], dict]:
    results: dict[tuple[str, int], dict] = {}
    failed: list[str] = []

    def collect(model: str, group: Sequence[int], wait: Callable[[], dict[int, dict]]) -> None:
        """Store the job's results, else note its error: the other jobs go on, and every
        failed job is named once all have ended."""
        name = f"{model} seed{'s' if len(group) > 1 else ''} {','.join(map(str, group))}"
        try:
            batch = wait()
        except Exception as error:
            error = getattr(error, "cause", None) or error  # Ray wraps the task's exception
            line = str(error).partition("\n")[0]
            failed.append(f"{name}: {type(error).__name__}: {line}")
            if progress:
                progress(f"failed {name}")
            return
        for seed, result in batch.items():
            results[model, seed] = result
        if progress:
            progress(f"finished {name}")

    if backend == "local":
        with ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            futures = {}
            for model, group, config, path, held, algorithm in jobs:
                job = (config, group, path, overwrite, held, algorithm, push)
                futures[pool.submit(_run_seeds, *job)] = (model, group)
            for future, (model, group) in futures.items():
                collect(model, group, future.result)
    elif backend == "ray":
        try:
            import ray
        except ImportError:
            raise ValueError(
                "the ray backend needs Ray: pip install 'guidewalk[distributed]'"
            ) from None
        if address is None:  # a local instance, kept on the loopback interface
            ray.init(
                _node_ip_address="127.0.0.1",
                include_dashboard=False,
                ignore_reinit_error=True,
                log_to_driver=False,
            )
        else:
            ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
        task = ray.remote(_run_seeds)
        refs = {
            task.remote(config, group, path, overwrite, held, algorithm, push): (model, group)
            for model, group, config, path, held, algorithm in jobs
        }
        for ref, (model, group) in refs.items():
            collect(model, group, functools.partial(ray.get, ref))
    else:
        raise ValueError(f'backend must be "local" or "ray", got {backend!r}')
    if failed:
        raise ExperimentJobsError(
            f"{len(failed)} of {len(jobs)} jobs failed ({'; '.join(failed)}); the other jobs' "
            "runs are kept: remove the cause, then run again with --resume"
        )
    return results


@dataclass(frozen=True)
class LearningCurve:
    """A run's progress.csv, read once: each iteration's unassisted evaluation."""

    steps: np.ndarray
    distance: np.ndarray
    """Median distance in 10 s."""
    fell: np.ndarray
    """Whether any start fell."""
    band_failed: np.ndarray
    """Gait-band criteria failed (0: in the band); NaN for a run from before the column."""

    @classmethod
    def read(cls, path: str | Path) -> LearningCurve:
        with Path(path).open(newline="") as handle:
            rows = list(csv.DictReader(handle))
        return cls(
            np.array([int(r["step"]) for r in rows]),
            np.array([float(r["eval_distance"]) for r in rows]),
            np.array([float(r["eval_fell"]) != 0.0 for r in rows], dtype=bool),
            np.array([float(r.get("eval_band_failed") or "nan") for r in rows]),
        )

    def curve(self) -> tuple[np.ndarray, np.ndarray]:
        """(steps, distance), as `plot_learning_curves` takes it."""
        return self.steps, self.distance

    def best_so_far(self) -> tuple[np.ndarray, np.ndarray]:
        """(steps, farthest evaluation without a fall up to each step; 0 before any)."""
        walked = np.where(self.fell, 0.0, self.distance)
        return self.steps, np.maximum.accumulate(np.maximum(walked, 0.0))

    def walking_record(self, threshold: float) -> tuple[float, float]:
        """The first step whose evaluation walked at least `threshold` m without a fall (NaN
        if none did), and the farthest evaluation without a fall (the run's best_policy.pt by
        the old rule; 0 if every one fell)."""
        reached = self.steps[~self.fell & (self.distance >= threshold)]
        best = float(self.distance[~self.fell].max()) if (~self.fell).any() else 0.0
        return (float(reached[0]) if reached.size else float("nan")), best

    def first_in_band(self) -> float:
        """The first step whose evaluation was in the gait band; NaN if none was."""
        reached = self.steps[self.band_failed == 0]
        return float(reached[0]) if reached.size else float("nan")


def summarise_experiment(
    out: Path,
    models: Sequence[str],
    seeds: int,
    robot: str,
    threshold: float | None,
    results: dict[tuple[str, int], dict],
    controller: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The table (per model: median, interquartile range and bootstrap 95 % interval over the
    seeds; Mann-Whitney U of p+or against each other model on steps to walk and best
    distance), written as table.csv and table.md, and the learning-curve figure; with
    `controller` (`controller_summary`), its row after the models' and its distance in the
    figure."""
    threshold = profile(robot).walking_threshold if threshold is None else threshold
    table: dict[str, dict[str, Any]] = {}
    raw: dict[str, tuple[list[float], list[float]]] = {}
    curves: Curves = {}
    best: Curves = {}
    for model in models:
        runs = [results[model, seed] for seed in range(seeds)]
        progress = [
            RunDir.seed_folder(out / model, seed) / RunDir.PROGRESS for seed in range(seeds)
        ]
        logs = [LearningCurve.read(path) for path in progress]
        curves[model] = [log.curve() for log in logs]
        best[model] = [log.best_so_far() for log in logs]
        records = [log.walking_record(threshold) for log in logs]
        reached = [steps for steps, _ in records]
        banded = [log.first_in_band() for log in logs]
        row: dict[str, Any] = {
            "steps_to_walk": describe(reached),
            "seeds_walking": int(np.isfinite(reached).sum()),
            "steps_to_band": describe(banded),
            "seeds_reaching_band": int(np.isfinite(banded).sum()),
            "seeds_in_band": int(sum(run["in_band"] for run in runs)),
            "best_distance": describe([best for _, best in records]),
        }
        for metric in TABLE_METRICS:
            row[metric] = describe([run[metric] for run in runs])
        if all("pushed_success_rate" in run for run in runs):
            row["pushed_success_rate"] = describe([run["pushed_success_rate"] for run in runs])
            row["seeds_in_band_pushed"] = int(sum(run["pushed_in_band"] for run in runs))
        raw[model] = (reached, [best for _, best in records])
        table[model] = row
    never = 2.0 * max(float(steps[-1]) for runs in curves.values() for steps, _ in runs)
    if "p+or" in raw:
        for model in models:
            if model != "p+or":
                table[model]["u_test_p"] = {
                    "steps_to_walk": mann_whitney(raw["p+or"][0], raw[model][0], never),
                    "best_distance": mann_whitney(raw["p+or"][1], raw[model][1], 0.0),
                }
    reference = None
    if controller is not None:
        controller = {
            **{
                metric: controller[metric]
                for metric in (*TABLE_METRICS, *PUSHED)
                if metric in controller
            },
            "in_band": bool(controller.get("in_band", False)),
            "failed": list(controller.get("failed", [])),
        }
        reference = (CONTROLLER, controller["distance_10s"])
    path = out / "learning_curves.png"
    figure = plot_learning_curves(curves, path, threshold, best, reference)
    _write_tables(out, table, threshold, seeds, controller)
    summary = {
        "robot": robot,
        "seeds": seeds,
        "threshold": threshold,
        "table": table,
        **({CONTROLLER: controller} if controller is not None else {}),
        "figure": str(figure),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def _write_tables(
    out: Path,
    table: dict[str, dict[str, Any]],
    threshold: float,
    seeds: int,
    controller: dict[str, Any] | None = None,
) -> None:
    pushed = all("pushed_success_rate" in row for row in table.values())
    columns = ["steps_to_walk", "steps_to_band", "best_distance", *TABLE_METRICS]
    columns += ["pushed_success_rate"] if pushed else []
    counts = ["seeds_walking", "seeds_in_band", *(["seeds_in_band_pushed"] if pushed else [])]
    stats_ = ("median", "q25", "q75", "ci_low", "ci_high")
    with (out / "table.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        header = ["model", *counts, *(f"{c}_{k}" for c in columns for k in stats_)]
        writer.writerow([*header, "u_p_steps_to_walk", "u_p_best_distance"])
        for model, row in table.items():
            cells = [row[c][k] for c in columns for k in stats_]
            tests = row.get("u_test_p", {})
            u = [tests.get("steps_to_walk", ""), tests.get("best_distance", "")]
            writer.writerow([model, *(row[c] for c in counts), *cells, *u])
        if controller is not None:  # one walker, no seeds: its figure in every statistic
            cells = [controller.get(c, "") for c in columns for _ in stats_]
            bands = [int(controller["in_band"])]
            bands += [int(controller.get("pushed_in_band", 0))] if pushed else []
            writer.writerow([CONTROLLER, "", *bands, *cells, "", ""])
    lines = [
        f"Unassisted, 10-s episodes; walking = at least {threshold:g} m without a fall. Median "
        "[interquartile range] (bootstrap 95 % interval of the median) over the seeds; "
        "steps_to_walk over the seeds that walked, steps_to_band over those whose 5-start "
        "evaluation was once in the gait band (its criteria on those starts' medians; "
        "- for runs from before it was logged). These and best_distance (the farthest "
        "5-start evaluation without a fall) come from the learning curve; the other "
        "columns are medians over 20 perturbed starts of each seed's best policy (the final "
        "one where no evaluation kept one), and seeds in band counts the seeds whose best "
        "policy is in the robot's gait band"
        + (
            " (pushed: the same starts pushed, whose pushed_success_rate is the last column)"
            if pushed
            else ""
        )
        + ". p (U) is the two-sided Mann-Whitney U p-value of p+or "
        "against the model, on steps to walk (seeds that never walked count as twice the "
        "budget) and on best distance; tied where both models' seeds have one and the same "
        "figure, which no rank test can tell apart.",
        "",
        "| model | seeds walking | seeds in band | "
        + " | ".join(columns)
        + " | p (U), steps / best |",
        "|---" * (len(columns) + 4) + "|",
    ]
    for model, row in table.items():
        cells = [_cell(row[c]) for c in columns]
        tests = row.get("u_test_p")
        u = " / ".join(_p(tests[c]) for c in ("steps_to_walk", "best_distance")) if tests else "-"
        band = f"{row['seeds_in_band']} of {seeds}"
        band += f" (pushed: {row['seeds_in_band_pushed']})" if pushed else ""
        lines.append(
            f"| {model} | {row['seeds_walking']} | {band} | " + " | ".join(cells) + f" | {u} |"
        )
    if controller is not None:
        verdict = "in band" if controller["in_band"] else "fails " + ", ".join(controller["failed"])
        if pushed:
            verdict += " (pushed: " + ("in" if controller.get("pushed_in_band") else "out") + ")"
        cells = [f"{controller[c]:.3g}" if c in controller else "-" for c in columns]
        lines.append(f"| {CONTROLLER} | - | {verdict} | " + " | ".join(cells) + " | - |")
        lines += [
            "",
            f"{CONTROLLER}: the stepping controller that g+or is cloned from, from the same 20 "
            "starts (it does not learn: no seeds, no learning curve).",
        ]
    (out / "table.md").write_text("\n".join(lines) + "\n")


def _p(value: float) -> str:
    """A U test's p-value as the table gives it: NaN, where no test could be made, as tied."""
    return "tied" if math.isnan(value) else f"{value:.2g}"


def _cell(d: dict[str, float]) -> str:
    if not d["n"]:
        return "-"
    return (
        f"{d['median']:.3g} [{d['q25']:.3g}, {d['q75']:.3g}] ({d['ci_low']:.3g}-{d['ci_high']:.3g})"
    )


Curves = dict[str, list[tuple[np.ndarray, np.ndarray]]]
"""Per model, one (steps, unassisted distance) curve per seed."""


def plot_learning_curves(
    curves: Curves,
    path: str | Path,
    threshold: float | None = None,
    best: Curves | None = None,
    reference: tuple[str, float] | None = None,
) -> Path:
    """Median unassisted distance against training steps per model, with a bootstrap 95 %
    band of the median (the table's); with `best`, a second panel of the same for the best
    evaluation without a fall so far (the distance of best_policy.pt), which shows when each
    model first walks; `reference`, (name, distance), draws a walker's distance across both
    (the stepping controller's)."""
    panels = [(curves, "Median learning curves (bootstrap 95 % bands of the median)")]
    if best is not None:
        panels.append((best, "Best evaluation without a fall so far (best_policy.pt)"))
    fig = Figure(figsize=(7.5, 4.5 * len(panels)), layout="constrained")
    for ax, (panel, title) in zip(np.atleast_1d(fig.subplots(len(panels))), panels, strict=True):
        for model, runs in panel.items():
            length = min(len(steps) for steps, _ in runs)
            steps = runs[0][0][:length]
            values = np.array([distance[:length] for _, distance in runs])
            low, high = bootstrap_median(values.T, resamples=2_000)
            label = f"{model} ({len(runs)} seeds)"
            ax.plot(steps, np.median(values, axis=0), label=label, **point_markers(len(steps)))
            ax.fill_between(steps, low, high, alpha=0.2)
        if threshold is not None:
            ax.axhline(threshold, color="0.5", ls="--", lw=0.8, label=f"walking ({threshold:g} m)")
        if reference is not None:
            name, distance = reference
            ax.axhline(distance, color="k", ls=":", lw=1.2, label=f"{name} ({distance:.2f} m)")
        ax.set(xlabel="environment steps", ylabel="unassisted distance in 10 s [m]", title=title)
        ax.legend()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
