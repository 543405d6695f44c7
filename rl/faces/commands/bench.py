"""`guidewalk bench env|train|trainer|learn`: figures of speed and of learning, not pass/fail."""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import Any

from rl.faces.commands.config_options import (
    LEARNER_OPTIONS,
    RUN_OPTIONS,
    add_options,
    configured,
    option,
)
from rl.faces.commands.values import numbers

__all__ = ["register"]

_OWN_OPTIONS = tuple(option(name) for name in ("robot", "steps", "reward", "parent"))
"""The options of `bench learn` that set its runs' configuration, besides the shared ones."""
_TRAINER_OPTIONS = tuple(
    option(name) for name in ("robot", "reward", "parent", "init", "eval_every", "checkpoint_every")
)
"""The options of `bench trainer` that set its runs' configuration, besides the shared ones."""


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    bench = subparsers.add_parser("bench", help="benchmarks (figures, not pass/fail)")
    kinds = bench.add_subparsers(dest="kind", required=True, metavar="KIND")
    env = kinds.add_parser(
        "env",
        parents=[common],
        help="env steps/s with random actions against the physics alone, and their ratio",
    )
    env.add_argument("--robot", default="infant-planar", choices=_bench_robots())
    env.add_argument("--steps", type=int, default=20_000, help="env steps per run")
    env.add_argument(
        "--repeats", type=int, default=5, help="runs of each kind; the fastest of each counts"
    )
    env.add_argument("--seed", type=int, default=0, help="seed of the random actions")
    env.set_defaults(run=_run_env)
    bench_train = kinds.add_parser(
        "train",
        parents=[common],
        help="DDPG update throughput against Stable-Baselines3's DDPG at identical settings",
    )
    bench_train.add_argument("--robot", default="infant-planar", help="robot name")
    bench_train.add_argument(
        "--net", type=numbers(int, None, "WIDTHS"), default="400,300", help="hidden layer widths"
    )
    bench_train.add_argument(
        "--steps", type=int, default=3000, help="timed training steps of each implementation"
    )
    bench_train.add_argument(
        "--seeds",
        type=int,
        default=1,
        metavar="K",
        help="also time K learners trained together (`train --seeds`): aggregate steps/s, "
        "ratio to one learner, FLOP share, peak memory and full replay-buffer bytes",
    )
    bench_train.set_defaults(run=_run_train)
    bench_trainer = kinds.add_parser(
        "trainer",
        parents=[common],
        help="the whole trainer against its bare learner: steps/s, ratio, and where the "
        "trainer's time goes",
        description="Train as `train --robot R --steps N` would (the profile's parent, mirrored "
        "transitions, evaluations, checkpoints, best-policy selection), seeds 0..K-1 in one "
        "batch, and the bare learner of the same settings on the same environment beside it, "
        "both from --init's policy if given (for episodes as long as a walking policy's). "
        "Prints the trainer's time in shares (update, env step with parent and reward, "
        "evaluation, checkpoint, other) and its steps/s against the learner's. Below "
        "--checkpoint-every steps, the evaluation and checkpoint intervals are scaled by "
        "--steps over it; the shares count evaluations, checkpoints and the final selection "
        "at the proportion they have in a run of the given intervals and the default length. "
        "Figures, not pass/fail.",
    )
    for each in _TRAINER_OPTIONS:
        each.add_to(bench_trainer)
    bench_trainer.add_argument(
        "--seeds", type=int, default=1, metavar="K", help="seeds 0..K-1, trained in one batch"
    )
    bench_trainer.add_argument(
        "--steps", type=int, default=20_000, help="training steps of each seed"
    )
    bench_trainer.add_argument(
        "--eval-process",
        action="store_true",
        help="the trainer's evaluations in a process of their own (`train --eval-process`)",
    )
    add_options(bench_trainer)
    bench_trainer.set_defaults(run=_run_trainer, render=_render_trainer)
    bench_learn = kinds.add_parser(
        "learn",
        parents=[common],
        help="this learner against Stable-Baselines3's TD3: best policies from 20 starts, "
        "median over seeds",
        description="Train guidewalk's learner (as `train` would, with the options below) and "
        "SB3's TD3 (64-64, noise 0.1, learning_starts 1000, no parent) on the same environment, "
        "reward, budget and seeds 0..K-1; each run's best policy is evaluated unassisted from "
        "20 perturbed starts. Figures, not pass/fail.",
    )
    option("robot").add_to(bench_learn)
    bench_learn.add_argument("--seeds", type=int, default=3, help="seeds 0..K-1")
    for name in ("steps", "reward"):
        option(name).add_to(bench_learn)
    option("parent").add_to(bench_learn, default="none")
    add_options(bench_learn)
    bench_learn.set_defaults(run=_run_learn)
    parsers.update(
        {
            "bench env": env,
            "bench train": bench_train,
            "bench trainer": bench_trainer,
            "bench learn": bench_learn,
        }
    )


def _bench_robots() -> tuple[str, ...]:
    from rl.profiles import PROFILES

    return tuple(name for name, p in PROFILES.items() if p.bench)


def _run_env(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.bench import benchmark
    from rl.profiles import profile

    p = profile(args.robot)  # the environment as the profile trains it
    return {
        "robot": args.robot,
        "env_id": p.env_id,
        **benchmark(
            p.env_id, steps=args.steps, repeats=args.repeats, seed=args.seed, **p.env_kwargs
        ),
    }


def _run_train(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.bench_train import benchmark_training
    from rl.profiles import profile

    return {
        "robot": args.robot,
        **benchmark_training(
            profile(args.robot).env_id, hidden=args.net, steps=args.steps, seeds=args.seeds
        ),
    }


def _run_trainer(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.bench_trainer import benchmark_trainer

    config = configured(args, (*_TRAINER_OPTIONS, *RUN_OPTIONS, *LEARNER_OPTIONS))
    return benchmark_trainer(
        replace(config, steps=args.steps), seeds=args.seeds, eval_process=args.eval_process
    )


def _render_trainer(result: dict[str, Any]) -> str:
    """The shares as a table under the run's figures."""
    from rl.faces.bench_trainer import SHARES

    i = result["intervals"]
    lines = [
        f"{result['robot']}, {result['seeds']} seed(s) x {result['steps']} steps; evaluation "
        f"every {i['eval_every']}, checkpoint every {i['checkpoint_every']} steps (defaults "
        f"scaled by {i['scaled_by']:.4g})"
        + ("; evaluations in a process of their own" if result["eval_process"] else ""),
        f"{'part':<12}{'seconds':>10}{'share':>9}",
    ]
    seconds = result["seconds"]
    measured = {
        **seconds,
        "evaluation": seconds["evaluation"] + seconds["selection"],
        "other": seconds["other"] + seconds["iteration"],
    }
    for name in SHARES:
        lines.append(f"{name:<12}{measured[name]:>10.2f}{result['shares'][name]:>9.1%}")
    lines.append(
        f"trainer {result['trainer_steps_per_s']:.1f} steps/s, bare learner "
        f"{result['learner_steps_per_s']:.1f} steps/s: ratio {result['ratio']:.3f}"
    )
    lines.append(
        "(shares and trainer steps/s at the default intervals' proportion; seconds measured)"
    )
    return "\n".join(lines)


def _run_learn(args: argparse.Namespace) -> dict[str, Any]:
    import sys

    from rl.faces.bench_learn import benchmark_learning

    options = (*_OWN_OPTIONS, *RUN_OPTIONS, *LEARNER_OPTIONS)
    return benchmark_learning(
        configured(args, options),
        args.seeds,
        progress=lambda message: print(message, file=sys.stderr),
    )
