"""`guidewalk tune-stepping`: the stepping controller's gains tuned by CMA-ES over MuJoCo
rollouts against the robot's gait band, kept as data (controllers/stepping_gains/) with the
command that tuned them."""

from __future__ import annotations

import argparse
import math
import shlex
import sys
from pathlib import Path
from typing import Any

from rl.faces.commands.baseline import STEPPING_ROBOTS
from rl.faces.commands.values import finite, name_value

__all__ = ["register", "render", "run"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    tune = subparsers.add_parser(
        "tune-stepping",
        parents=[common],
        help="tune the stepping controller's gains (CMA-ES over MuJoCo rollouts, gait band)",
        description="CMA-ES (the cma package) over the stepping controller's gains, each "
        "candidate walked from --episodes perturbed starts (every other one pushed with --push) "
        "and charged for falls and every gait-band criterion it misses. The best gains, if "
        "they beat the kept ones on the same starts, replace them in --folder with this "
        "command, the commit and their walk from --evaluate starts (`guidewalk baseline "
        "ROBOT` walks them again).",
    )
    tune.add_argument("--robot", required=True, choices=STEPPING_ROBOTS)
    tune.add_argument("--generations", type=int, default=40, help="CMA-ES generations")
    tune.add_argument("--popsize", type=int, default=12, help="candidates per generation")
    tune.add_argument("--episodes", type=int, default=4, help="starts per candidate")
    tune.add_argument(
        "--sigma", type=finite, default=0.15, help="initial step, in gains scaled to [0, 1]"
    )
    tune.add_argument("--seed", type=int, default=0, help="seed of the search and its starts")
    tune.add_argument(
        "--push",
        type=finite,
        default=2.0,
        help="impulse (N s) of every other start's push; 0 tunes unpushed (a first stage)",
    )
    tune.add_argument(
        "--action-noise",
        type=finite,
        default=0.0,
        help="Gaussian noise (in the action space's units) on every action of the rollouts",
    )
    tune.add_argument(
        "--from-defaults",
        action="store_true",
        help="start from SteppingGains' defaults instead of the kept gains",
    )
    tune.add_argument(
        "--set",
        type=name_value,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a starting gain (SteppingGains' field), over the kept gains or the defaults",
    )
    tune.add_argument(
        "--folder",
        type=Path,
        default=None,
        help="where the gains are kept (default: the package's)",
    )
    tune.add_argument("--evaluate", type=int, default=20, help="starts of the final walk")
    tune.set_defaults(run=run, render=render)
    parsers["tune-stepping"] = tune


def run(args: argparse.Namespace) -> dict[str, Any]:
    from tqdm import tqdm

    from controllers.stepping import GAINS_FOLDER
    from rl.learning.stepping_tuning import tune_and_keep

    for name, value in args.set:
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise ValueError(f"--set {name}: expected a finite number, got {value!r}")
    for name in ("generations", "popsize", "episodes", "evaluate"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name} must be at least 1, got {getattr(args, name)}")
    if not args.sigma > 0.0:
        raise ValueError(f"--sigma must be positive, got {args.sigma}")
    if args.push < 0.0:
        raise ValueError(f"--push must be an impulse >= 0 (N s), got {args.push}")
    if args.action_noise < 0.0:
        raise ValueError(f"--action-noise must be >= 0, got {args.action_noise}")
    command = _command(args)
    with tqdm(total=args.generations, unit="gen", file=sys.stderr, dynamic_ncols=True) as bar:

        def progress(generation: int, cost: float) -> None:
            bar.update(1)
            bar.set_postfix(cost=f"{cost:.3f}")

        return tune_and_keep(
            args.robot,
            command,
            folder=args.folder or GAINS_FOLDER,
            from_kept=not args.from_defaults,
            start=dict(args.set),
            evaluate=args.evaluate,
            generations=args.generations,
            popsize=args.popsize,
            episodes=args.episodes,
            sigma=args.sigma,
            seed=args.seed,
            push=args.push,
            action_noise=args.action_noise,
            progress=progress,
        )


def _command(args: argparse.Namespace) -> str:
    """The command that tunes again as `args` did, every search option written out."""
    words = ["guidewalk", "tune-stepping", "--robot", args.robot]
    for name in ("generations", "popsize", "episodes", "sigma", "seed", "push", "evaluate"):
        words += [f"--{name}", f"{getattr(args, name):g}"]
    if args.action_noise:
        words += ["--action-noise", f"{args.action_noise:g}"]
    if args.from_defaults:
        words.append("--from-defaults")
    for name, value in args.set:
        words += ["--set", f"{name}={value:g}"]
    if args.folder is not None:
        words += ["--folder", str(args.folder)]
    return shlex.join(words)


def render(result: dict[str, Any]) -> str:
    search = result["search"]
    lines = [
        f"stepping gains of {result['robot']}: cost {search['cost']:.3f} (start "
        f"{search['start_cost']:.3f}) after {search['generations']} generations, "
        f"{search['evaluations']} candidates, {search['seconds']:.0f} s; "
        + ("kept" if result["kept"] else "not better than the kept gains: not kept"),
        *(f"  {name:14s} {value:+.4f}" for name, value in result["gains"].items()),
    ]
    for label in ("walk", "pushed"):
        walk = result[label]
        verdict = "in the band" if walk["in_band"] else "fails " + ", ".join(walk["failed"])
        lines.append(
            f"{label}: {walk['distance']:.2f} m, {walk['speed']:.2f} m/s, {walk['cadence']:.2f} "
            f"steps/s, double support {walk['double_support']:.0%}, success "
            f"{walk['success_rate']:.0%} of {walk['episodes']}; {verdict}"
        )
    return "\n".join(lines)
