"""`guidewalk experiment`: the paper's four models (or some of them) over seeds, with their
table and figure."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rl.faces.commands.config_options import (
    LEARNER_OPTIONS,
    RUN_OPTIONS,
    add_options,
    configured,
    option,
)

__all__ = ["register", "render", "run"]

_OWN_OPTIONS = (option("robot"), option("steps"), option("eval_every"))


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    experiment = subparsers.add_parser(
        "experiment",
        parents=[common],
        help="the paper's four models (p+or, or, p+for, for) over seeds: table and figure",
    )
    option("robot").add_to(experiment)
    experiment.add_argument("--seeds", type=int, default=5, help="seeds 0..K-1 per model")
    option("steps").add_to(experiment)
    experiment.add_argument(
        "--models",
        default="p+or,or,p+for,for",
        help="comma-separated models to run: the paper's four; on robots with stepping gains, "
        "g+or, the stepping controller cloned and fine-tuned, gb+or, guided by its actions "
        "blended into the learner's, and gi+or, paid for its closeness to them; and on "
        "Model_or's environment and reward without a parent, one seed at a time, sb3 for "
        "Stable-Baselines3's TD3, sac for its SAC and crossq for "
        "sb3-contrib's CrossQ (pip install sb3-contrib), each with its library's defaults but "
        "the learner's hidden layers",
    )
    option("eval_every").add_to(experiment)
    add_options(experiment)
    experiment.add_argument(
        "--threshold",
        type=float,
        help="unassisted distance in 10 s (m) that counts as walking (default: the robot's)",
    )
    experiment.add_argument(
        "--backend",
        default="local",
        choices=("local", "ray"),
        help="local: a process pool on this machine; ray: Ray tasks, for more than one machine",
    )
    experiment.add_argument(
        "--no-batch",
        dest="batch",
        action="store_false",
        help="one process (or Ray task) per run, instead of one per model training its seeds "
        "together (`train --seeds`)",
    )
    experiment.add_argument(
        "--push",
        type=float,
        default=0.0,
        metavar="P",
        help="judge each seed's best policy (and the stepping controller) also from the same "
        "starts pushed with P N s (`evaluate --push`): the table's pushed columns",
    )
    experiment.add_argument("--workers", type=int, help="local processes (default: cores)")
    experiment.add_argument("--address", help="Ray cluster address (default: a local instance)")
    experiment.add_argument("--out", type=Path, required=True)
    replace_or_resume = experiment.add_mutually_exclusive_group()
    replace_or_resume.add_argument(
        "--overwrite", action="store_true", help="replace the runs that --out already holds"
    )
    replace_or_resume.add_argument(
        "--resume",
        action="store_true",
        help="continue the runs that --out holds (from their checkpoints to --steps; finished "
        "ones are evaluated again) and train the rest: an interrupted experiment, a model's "
        "runs made by `train --seeds` with the same options, or more seeds than --out holds",
    )
    experiment.set_defaults(run=run, render=render)
    parsers["experiment"] = experiment


def run(args: argparse.Namespace) -> dict[str, Any]:
    import sys

    from rl.learning.experiment import run_experiment

    return run_experiment(
        configured(args, (*_OWN_OPTIONS, *RUN_OPTIONS, *LEARNER_OPTIONS)),
        args.seeds,
        args.out,
        models=tuple(args.models.split(",")),
        backend=args.backend,
        workers=args.workers,
        address=args.address,
        threshold=args.threshold,
        progress=lambda message: print(message, file=sys.stderr),
        overwrite=args.overwrite,
        batch=args.batch,
        resume=args.resume,
        push=args.push,
    )


def render(result: dict[str, Any]) -> str:
    table = (Path(result["figure"]).parent / "table.md").read_text()
    return f"{table}\nfigure: {result['figure']}"
