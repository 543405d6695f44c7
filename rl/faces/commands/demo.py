"""`guidewalk demo`: the passive gait's analysis, then Model p+or trained on the compass
walker."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["register", "render", "run"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    demo = subparsers.add_parser(
        "demo",
        parents=[common],
        help="the main job: passive-gait analysis, then Model p+or trained on the compass walker",
    )
    demo.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    demo.add_argument("--steps", type=int, default=100_000, help="training steps")
    demo.add_argument("--seed", type=int, default=0)
    demo.set_defaults(run=run, render=render)
    parsers["demo"] = demo


def run(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.demo import run_demo

    return run_demo(args.out, steps=args.steps, seed=args.seed)


def render(result: dict[str, Any]) -> str:
    from rl.faces.demo import render_demo

    return render_demo(result)
