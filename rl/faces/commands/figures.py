"""`guidewalk figures`: a training run's figures."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rl.faces.commands.policy_source import (
    add_controller,
    add_policy_source,
    policy_source,
    required_source,
)

__all__ = ["register", "run"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    figures = subparsers.add_parser(
        "figures",
        parents=[common],
        help="a training run's figures: learning curve, assistance, orthant timeline, phases "
        "(a stepping controller's: its rollout's)",
    )
    add_policy_source(figures, "a training run's folder")
    add_controller(figures)
    figures.add_argument("--out", type=Path, required=True, help="folder for the PNG files")
    figures.add_argument("--seed", type=int, default=0, help="seed of the unassisted rollout")
    figures.set_defaults(run=run)
    parsers["figures"] = figures


def run(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.figures import write_controller_figures, write_run_figures

    if args.controller is not None:
        policy_source(args)  # refuses a run folder or a shipped policy beside it
        return write_controller_figures(args.controller, args.out, seed=args.seed)
    run_dir, best = required_source(args)
    return write_run_figures(run_dir, args.out, seed=args.seed, best=best)
