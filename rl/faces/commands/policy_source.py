"""The policy that `evaluate`, `view` and `figures` act with: a run folder's (with --best, its
best one) or a shipped one by name (--pretrained, `rl.learning.pretrained`); `view` and
`figures` also take a robot's stepping controller (--controller, `controllers.stepping`)."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_controller", "add_policy_source", "policy_source", "required_source"]


def add_policy_source(parser: argparse.ArgumentParser, run_help: str) -> None:
    """The run folder (optional: --pretrained may stand for it), --best and --pretrained."""
    parser.add_argument("run_dir", type=Path, nargs="?", help=run_help)
    parser.add_argument(
        "--best",
        action="store_true",
        help="the run's best policy (best_policy.pt: in the gait band, then the highest success "
        "rate, gait-band criteria met and median distance, of the training's evaluations, the "
        "top 5 of them evaluated again from 20 starts when training ends), not its final one",
    )
    parser.add_argument(
        "--pretrained",
        metavar="NAME",
        help="a shipped policy in place of a run folder, e.g. infant-planar/p+or (its run's "
        "best policy; rl/pretrained/README.md lists them)",
    )


def add_controller(parser: argparse.ArgumentParser) -> None:
    """--controller ROBOT: the robot's stepping controller with its tuned gains instead of a
    policy (what `guidewalk baseline ROBOT` judges)."""
    from rl.faces.commands.baseline import STEPPING_ROBOTS

    parser.add_argument(
        "--controller",
        metavar="ROBOT",
        choices=STEPPING_ROBOTS,
        help="the robot's stepping controller (tuned gains) in place of a policy: "
        + ", ".join(STEPPING_ROBOTS),
    )


def policy_source(args: argparse.Namespace) -> tuple[Path | None, bool]:
    """The run folder given (None if none) and whether its best policy; for --pretrained, the
    shipped policy's folder (a run folder of its best policy)."""
    if getattr(args, "controller", None) is not None and (args.run_dir or args.pretrained):
        raise ValueError("give a run folder, --pretrained NAME or --controller ROBOT, one of them")
    if args.pretrained is None:
        return args.run_dir, args.best
    if args.run_dir is not None:
        raise ValueError("give a run folder or --pretrained NAME, not both")
    from rl.learning.pretrained import pretrained

    return pretrained(args.pretrained), True


def required_source(args: argparse.Namespace) -> tuple[Path, bool]:
    """`policy_source`, which must name a policy."""
    run_dir, best = policy_source(args)
    if run_dir is None:
        raise ValueError(f"{args.command} takes a run folder or --pretrained NAME")
    return run_dir, best
