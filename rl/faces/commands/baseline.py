"""`guidewalk baseline TARGET`: the model-based walkers that the learners are measured
against: the compass's virtual gravity, and the jointed bipeds' stepping controller
(`controllers.stepping`, with the gains `guidewalk tune-stepping` keeps). A target is one
function of TARGETS that adds its parser (with its `run`)."""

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


STEPPING_ROBOTS = ("infant-planar", "infant", "mimo")
"""The robots the stepping controller has tuned gains for (controllers/stepping_gains/)."""


def _stepping(robot: str) -> Callable[..., argparse.ArgumentParser]:
    def add_target(
        targets: argparse._SubParsersAction, common: argparse.ArgumentParser
    ) -> argparse.ArgumentParser:
        parser = targets.add_parser(
            robot,
            parents=[common],
            help=f"the stepping controller on {robot}, from many perturbed starts",
            description="The SIMBICON-style stepping controller (controllers.stepping) with "
            f"{robot}'s tuned gains, unassisted, from --episodes perturbed starts (the "
            "profile's evaluation start noise), then from the same starts pushed at the "
            "pelvis: every gait figure and the gait band's verdict, as `guidewalk evaluate` "
            "gives them for a policy.",
        )
        parser.add_argument("--episodes", type=int, default=20, help="perturbed starts")
        parser.add_argument("--seed", type=int, default=0, help="seed of the first start")
        parser.add_argument(
            "--push",
            type=finite,
            default=2.0,
            metavar="P",
            help="impulse (N s) of the pushed starts, at a random time in [2, 8] s, forward "
            "and backward in turn; 0 leaves them out",
        )
        parser.add_argument(
            "--action-noise",
            type=finite,
            default=0.0,
            metavar="SIGMA",
            help="Gaussian noise on every action, clipped to the action space: how much of a "
            "learner's exploration the walk survives",
        )
        parser.set_defaults(run=_run_stepping, render=_render_stepping, robot=robot)
        return parser

    return add_target


def _run_stepping(args: argparse.Namespace) -> dict[str, Any]:
    from rl.learning.baselines import legged_baseline

    if args.episodes < 1:
        raise ValueError(f"--episodes must be at least 1, got {args.episodes}")
    if args.push < 0.0:
        raise ValueError(f"--push must be an impulse >= 0 (N s), got {args.push}")
    if args.action_noise < 0.0:
        raise ValueError(f"--action-noise must be >= 0, got {args.action_noise}")
    return legged_baseline(
        args.robot, args.episodes, args.push, args.seed, action_noise=args.action_noise
    )


def _render_stepping(result: dict[str, Any]) -> str:
    from rl.faces.commands.evaluate import render

    shown = {"run": f"stepping controller on {result['robot']}", "policy": "tuned gains"}
    parts = [render({**result["walk"], **shown, "robot": result["robot"], "push": 0.0})]
    if "pushed" in result:
        pushed = {**result["pushed"], **shown, "robot": result["robot"], "push": result["push"]}
        parts.append(render(pushed))
    return "\n\n".join(parts)


TARGETS: dict[
    str, Callable[[argparse._SubParsersAction, argparse.ArgumentParser], argparse.ArgumentParser]
] = {"compass": _compass, **{robot: _stepping(robot) for robot in STEPPING_ROBOTS}}
"""Each target's name and the function that adds its parser to `guidewalk baseline`."""
