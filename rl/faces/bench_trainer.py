"""`guidewalk bench trainer`: the whole trainer beside its learner alone, and where its time goes.

The trainer runs a configuration as `guidewalk train` runs it (`guidewalk bench trainer`: the
robot's profile at N steps, with the parent, mirrored transitions, the schedule, evaluations,
checkpoints, the best policy's files and final selection), for seeds 0..K-1 in one batch, its
parts timed by `rl.learning.timings`.
Beside it, in the same process, the bare learner (`DDPG.learn`, what `bench train` times) of
the same settings learns on the same environment and reward, unassisted, for the same steps:
half before the trainer and half after, so that a drift of the machine's speed falls on both.
Building the trainer (tuning the parent) counts in neither. With `init` (`--init`), both start
from that policy, so that their episodes are as long as it walks. With `--eval-process` the
trainer's evaluations run in a process of their own; the evaluation share is then the time the
trainer waited for them.

A run evaluates every `eval_every` steps, checkpoints every `checkpoint_every` (by default 5000
and 20000) and ends with one final selection, once in `TrainConfig`'s default 100000 steps.
With N below `checkpoint_every`, both intervals are scaled by N over it, so that the run still
holds as many evaluations per checkpoint. Either way each evaluation (with its
iteration's end) and each checkpoint counts at the weight that brings them to the default
intervals' proportion: N / eval_every over the evaluations held, N / checkpoint_every over the
checkpoints held (a run also checkpoints at its end); the final selection counts N / steps. The
shares and the trainer's steps/s are of that weighted time; `seconds` gives the time measured.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import fields, replace
from typing import Any

from rl.learning.config import TrainConfig, make_env
from rl.learning.ddpg import DDPG, DDPGBatch
from rl.learning.run_dir import RunDir
from rl.learning.timings import Timings
from rl.learning.trainer import Trainer, run_batch

__all__ = ["SHARES", "benchmark_trainer"]

SHARES = ("update", "env", "evaluation", "checkpoint", "other")
_DEFAULT_STEPS = next(f.default for f in fields(TrainConfig) if f.name == "steps")
"""A run's length by default, in which it selects its best policy once."""


def benchmark_trainer(
    config: TrainConfig, seeds: int = 1, eval_process: bool = False
) -> dict[str, Any]:
    """The trainer's and the bare learner's steps/s for `config` (aggregate over `seeds`),
    their ratio, and the trainer's time in shares (module docstring); `eval_process` as
    `run_batch` takes it."""
    if seeds < 1:
        raise ValueError(f"seeds must be at least 1, got {seeds}")
    steps = config.steps
    given = {name: getattr(config, name) for name in ("eval_every", "checkpoint_every")}
    scale = min(1.0, steps / config.checkpoint_every)
    every = {name: max(1, round(n * scale)) for name, n in given.items()}
    config = replace(config, **every).resolved()
    timings = Timings()
    with tempfile.TemporaryDirectory() as folder:
        trainers = [
            Trainer(replace(config, seed=seed), RunDir.seed_folder(folder, seed))
            for seed in range(seeds)
        ]
        learner = _learner(trainers)
        learner_seconds = _timed(learner.learn, steps // 2)
        trainer_seconds = _timed(run_batch, trainers, False, timings, eval_process)
    learner_seconds += _timed(learner.learn, steps - steps // 2)
    held = {name: timings.calls[name] / seeds for name in ("iteration", "checkpoint")}
    weights = {
        "evaluation": steps / given["eval_every"] / held["iteration"],
        "checkpoint": steps / given["checkpoint_every"] / held["checkpoint"],
        "selection": steps / _DEFAULT_STEPS,
    }
    seconds = {**timings.seconds, "other": trainer_seconds - sum(timings.seconds.values())}
    weighted = _weighted_shares(seconds, weights)
    total = sum(weighted.values())
    trainer_rate, learner_rate = seeds * steps / total, seeds * steps / learner_seconds
    return {
        "robot": config.robot,
        "seeds": seeds,
        "steps": steps,
        "eval_process": eval_process,
        "intervals": {
            **every,
            "scaled_by": scale,
            "evaluations": held["iteration"],
            "checkpoints": held["checkpoint"],
            "weights": weights,
        },
        "seconds": {**seconds, "trainer": trainer_seconds, "learner": learner_seconds},
        "shares": {name: value / total for name, value in weighted.items()},
        "trainer_steps_per_s": trainer_rate,
        "learner_steps_per_s": learner_rate,
        "ratio": trainer_rate / learner_rate,
    }


def _learner(trainers: Sequence[Trainer]) -> DDPGBatch:
    """The bare learners of the trainers' settings, each on its own unassisted environment of
    the run's reward, from its trainer's agent as built (the policy `--init` names, if any)."""
    agents = []
    for t in trainers:
        agent = DDPG(make_env(t.config), t.config.ddpg, t.config.seed)
        agent.load_state_dict(t.agent.state_dict(include_buffer=False))
        agents.append(agent)
    return DDPGBatch(agents)


def _timed(function: Callable[..., object], *args: Any) -> float:
    """Seconds `function(*args)` takes."""
    start = time.perf_counter()
    function(*args)
    return time.perf_counter() - start


def _weighted_shares(seconds: dict[str, float], weights: dict[str, float]) -> dict[str, float]:
    """`SHARES`' seconds at the default intervals: the final selection is evaluation, an
    iteration's end beside its evaluation is other."""
    return {
        "update": seconds["update"],
        "env": seconds["env"],
        "evaluation": (
            weights["evaluation"] * seconds["evaluation"]
            + weights["selection"] * seconds["selection"]
        ),
        "checkpoint": weights["checkpoint"] * seconds["checkpoint"],
        "other": weights["evaluation"] * seconds["iteration"] + seconds["other"],
    }
