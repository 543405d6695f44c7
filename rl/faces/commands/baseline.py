"""`guidewalk baseline TARGET`: the model-based walkers that the learners are measured
against. A target is one function of TARGETS that adds its parser (with its `run`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from rl.faces.commands.values import finite

__all__ = ["TARGETS", "register"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    baseline = subparsers.add_parser("baseline", help="model-based baselines")
    targets = baseline.add_subparsers(dest="target", required=True, metavar="TARGET")
    for name, add_target in TARGETS.items():
        parsers[f"baseline {name}"] = add_target(targets, common)


def _compass(
    targets: argparse._SubParsersAction, common: argparse.ArgumentParser
) -> argparse.ArgumentParser:
    parser = targets.add_parser(
        "compass",
        parents=[common],
        help="Asano's virtual-gravity walker (harnack preset, flat ground, 10 s)",
    )
    parser.add_argument("--virtual-slope", type=finite, default=0.07, help="virtual slope (rad)")
    parser.set_defaults(run=_run_compass)
    return parser


def _run_compass(args: argparse.Namespace) -> dict[str, Any]:
    from rl.learning.baselines import compass_baseline

    return compass_baseline(virtual_slope=args.virtual_slope)


TARGETS: dict[
    str, Callable[[argparse._SubParsersAction, argparse.ArgumentParser], argparse.ArgumentParser]
] = {"compass": _compass}
"""Each target's name and the function that adds its parser to `guidewalk baseline`."""
