"""Commands of the analytic core: `analyze compass|symbolic|robot` and `automaton validate`."""

from __future__ import annotations

import argparse
import functools
from pathlib import Path
from typing import Any

__all__ = ["register"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    analyze = subparsers.add_parser(
        "analyze", help="dynamics analysis of the compass walker and robots"
    )
    targets = analyze.add_subparsers(dest="target", required=True, metavar="TARGET")

    compass = targets.add_parser(
        "compass", parents=[common, _walker_options()], help="passive limit cycle on a slope"
    )
    compass.add_argument("--figure", type=Path, help="write the phase portrait (PNG) here")
    compass.set_defaults(run=_analyze_compass, render=_render_compass)
    parsers["analyze compass"] = compass

    symbolic = targets.add_parser(
        "symbolic", parents=[common], help="CasADi symbolic dynamics against Pinocchio"
    )
    symbolic.add_argument("--model", default="compass", help="compass, bolt or talos_legs")
    symbolic.add_argument("--states", type=int, default=1000, help="random states to compare")
    symbolic.add_argument("--seed", type=int, default=0)
    symbolic.set_defaults(run=_analyze_symbolic)

    robot = targets.add_parser("robot", parents=[common], help="mass, geometry, MuJoCo agreement")
    robot.add_argument("name", help="robot name (see `guidewalk robots`)")
    robot.set_defaults(run=_analyze_robot)

    automaton = subparsers.add_parser("automaton", help="the orthant walking automaton")
    actions = automaton.add_subparsers(dest="action", required=True, metavar="ACTION")
    validate = actions.add_parser(
        "validate",
        parents=[common, _walker_options()],
        help="check the automaton against the walker's flow, reset map and limit cycle",
    )
    variants = _automata()
    validate.add_argument(
        "--automaton",
        default="paper",
        metavar="{" + ",".join(variants) + "}",
        help="the automaton to check (default: paper, the paper's as written); the reward's "
        f"default automaton, which `train --automaton` sets, is {variants[0]}",
    )
    validate.add_argument(
        "--verbose",
        action="store_true",
        help="also list every face transition that the flow allows and the automaton lacks",
    )
    validate.set_defaults(run=_validate_automaton, render=_render_validation)


def _automata() -> tuple[str, ...]:
    """The automata by name, the reward's default first."""
    from toolbox.automaton import AUTOMATA, DEFAULT_AUTOMATON

    return (DEFAULT_AUTOMATON, *(name for name in AUTOMATA if name != DEFAULT_AUTOMATON))


def _walker_options() -> argparse.ArgumentParser:
    options = argparse.ArgumentParser(add_help=False)
    options.add_argument("--params", default="goswami", help="parameter preset: goswami or harnack")
    options.add_argument("--slope", type=float, default=0.0525, help="ground slope (rad)")
    for name in ("leg-mass", "hip-mass", "a", "b", "g"):
        options.add_argument(f"--{name}", type=float, help=f"override the preset's {name}")
    return options


def _walker(args: argparse.Namespace):
    from robots.compass import compass_params
    from toolbox.compass import CompassWalker

    overrides = {
        key: getattr(args, key)
        for key in ("leg_mass", "hip_mass", "a", "b", "g")
        if getattr(args, key) is not None
    }
    return CompassWalker(compass_params(args.params, **overrides), slope=args.slope)


def _analyze_compass(args: argparse.Namespace) -> dict[str, Any]:
    from toolbox.limit_cycle import find_limit_cycle

    walker = _walker(args)
    cycle = find_limit_cycle(walker)
    args.analysed = (walker, cycle)  # for options that higher layers add to this command
    result: dict[str, Any] = {
        "params": walker.params.as_dict(),
        "slope": walker.slope,
        **cycle.summary(),
    }
    if args.figure:
        from toolbox.plots import plot_limit_cycle

        result["figure"] = str(plot_limit_cycle(walker, cycle, args.figure))
    return result


def _render_compass(result: dict[str, Any]) -> str:
    labels = ("theta1", "theta2", "dtheta1", "dtheta2")
    lines = [
        f"Passive limit cycle of the compass walker ({result['slope']:.4g} rad slope)",
        "  state         post-impact   pre-impact",
    ]
    for label, post, pre in zip(labels, result["fixed_point"], result["pre_impact"], strict=True):
        lines.append(f"  {label:<12}{post:>12.6f}{pre:>13.6f}")
    multipliers = ", ".join(
        f"{re:.4f}{im:+.4f}j" if im else f"{re:.4f}" for re, im in result["floquet_multipliers"]
    )
    lines += [
        f"  period       {result['period']:.6f} s",
        f"  step length  {result['step_length']:.6f} m",
        f"  speed        {result['speed']:.6f} m/s",
        f"  multipliers  {multipliers}",
        f"  stable       {'yes' if result['stable'] else 'no'}",
    ]
    if "figure" in result:
        lines.append(f"figure: {result['figure']}")
    return "\n".join(lines)


def _analyze_symbolic(args: argparse.Namespace) -> dict[str, Any]:
    from toolbox.symbolic import compare_with_pinocchio, symbolic_test_model

    if args.states < 1:
        raise ValueError(f"--states must be at least 1, got {args.states}")
    return {
        "model": args.model,
        **compare_with_pinocchio(
            symbolic_test_model(args.model), states=args.states, seed=args.seed
        ),
    }


def _analyze_robot(args: argparse.Namespace) -> dict[str, Any]:
    from robots.analysis import analyze_robot

    return analyze_robot(args.name)


def _validate_automaton(args: argparse.Namespace) -> dict[str, Any]:
    from toolbox.automaton import get_automaton
    from toolbox.validation import validate_automaton

    if args.verbose:
        args.render = functools.partial(_render_validation, verbose=True)
    return validate_automaton(_walker(args), get_automaton(args.automaton)).summary()


def _render_validation(result: dict[str, Any], verbose: bool = False) -> str:
    """The verdict first; the face transitions that the automaton lacks counted, or with
    `verbose` listed with the condition that shows each."""
    from toolbox.validation import describe_validation

    outside = [t for t in result["transitions"] if t["possible"] and not t["in_E"]]
    lines = [
        *describe_validation(result),
        f"  {len(outside)} of the {len(result['transitions'])} face transitions are allowed by "
        "the flow but not edges of the automaton" + ("" if verbose else " (--verbose lists them)"),
    ]
    if verbose:
        lines += [
            f"    {t['from']} -> {t['to']}: {t['counterexample']['condition']}" for t in outside
        ]
    return "\n".join(lines)
