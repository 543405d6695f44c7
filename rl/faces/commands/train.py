"""`guidewalk train`: one run, or several seeds in one batch, of DDPG with the parent system."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rl.faces.commands.config_options import (
    LEARNER_OPTIONS,
    RUN_OPTIONS,
    add_options,
    configured,
    option,
)

if TYPE_CHECKING:
    from rl.learning.config import TrainConfig

__all__ = ["register", "run"]

_OWN_OPTIONS = tuple(
    option(name)
    for name in (
        "robot",
        "reward",
        "automaton",
        "parent",
        "imitation",
        "schedule_params",
        "refill",
        "steps",
    )
)
_INIT = option("init")
_EVERY = (option("eval_every"), option("checkpoint_every"))
_CONFIG_OPTIONS = (
    *_OWN_OPTIONS,
    option("seed"),
    *_EVERY,
    _INIT,
    *RUN_OPTIONS,
    *LEARNER_OPTIONS,
)
"""Every option of `train` that sets a field of the run's configuration."""


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    train = subparsers.add_parser(
        "train",
        parents=[common],
        help="train DDPG with the parent system and an assistance schedule",
        description="Train DDPG on a robot's walking environment. The learning curve (unassisted "
        "evaluations) goes to DIR/progress.csv and DIR/tensorboard, checkpoints to "
        "DIR/checkpoint.pt and DIR/replay/, the final policy to DIR/policy.pt, the resolved "
        "configuration to DIR/config.json. With --seeds, the seeds train together in one "
        "batch (one process, their networks stacked; each seed's run as it would be alone) and "
        "seed S writes those files to DIR/seed<S>/. Options left out take --config's values, "
        "else the defaults shown.",
    )
    train.add_argument(
        "--config",
        type=Path,
        help="a run's config.json to train again (the options given override its fields)",
    )
    for each in _OWN_OPTIONS:
        each.add_to(train)
    option("seed").add_to(train)
    train.add_argument(
        "--seeds",
        metavar="SEEDS",
        help="train several seeds at once: N (0..N-1), A-B, or a comma list such as 0,2,5; "
        "seed S's run goes to --out/seed<S>/ (--resume continues them all)",
    )
    train.add_argument(
        "--workers",
        type=int,
        default=1,
        help="with --seeds: processes to split the seeds over, one batch each (a batch trains "
        "on one core)",
    )
    for each in (*_EVERY, _INIT):
        each.add_to(train)
    train.add_argument(
        "--eval-process",
        action="store_true",
        help="evaluate each iteration's policy in a process of its own, beside the training: "
        "faster where a core is left free (one seed or batch alone), the same results",
    )
    add_options(train)
    train.add_argument("--out", type=Path, required=True, help="run folder")
    runs = train.add_mutually_exclusive_group()
    runs.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out from its checkpoint to --steps",
    )
    runs.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run that --out holds (without it, train refuses such a folder)",
    )
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(run=run)
    parsers["train"] = train


def run(args: argparse.Namespace) -> dict[str, Any]:
    from rl.learning.run_dir import RunDir
    from rl.learning.trainer import parse_seeds, train, train_seeds

    if args.seeds is None:
        if args.workers != 1:
            raise ValueError("--workers splits --seeds over processes: give --seeds")
        last = train(
            train_config(args),
            args.out,
            resume=args.resume,
            progress=not args.no_progress,
            overwrite=args.overwrite,
            eval_process=args.eval_process,
        )
        return {"out": str(args.out), **last}
    if args.seed is not None:
        raise ValueError("give either --seed or --seeds")
    runs = train_seeds(
        train_config(args),
        parse_seeds(args.seeds),
        args.out,
        resume=args.resume,
        progress=not args.no_progress,
        overwrite=args.overwrite,
        workers=args.workers,
        eval_process=args.eval_process,
    )
    return {
        "out": str(args.out),
        "runs": [
            {"seed": seed, "out": str(RunDir.seed_folder(args.out, seed)), **last}
            for seed, last in runs.items()
        ],
    }


def train_config(args: argparse.Namespace) -> TrainConfig:
    """The run `train` was asked for: --config's fields (else TrainConfig's defaults for the
    robot), under the options given."""
    base = None if args.config is None else _saved_config(args.config)
    config = configured(args, _CONFIG_OPTIONS, base)
    # another source than --config's: the trainer takes its file's hash afresh
    return config if args.init is None else replace(config, init_sha256=None)


def _saved_config(path: Path) -> TrainConfig:
    import json

    from rl.learning.config import TrainConfig

    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"--config {path}: no such file") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"--config {path} is not JSON: {exc}") from None
    return TrainConfig.from_dict(data)
