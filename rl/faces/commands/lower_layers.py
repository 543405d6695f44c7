"""What the learning layer adds to the commands of the layers below: each robot's environment
in `guidewalk robots`, and `analyze compass --mujoco` (the MuJoCo walk lives here, so the
analytic layer need not know it)."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    robots = parsers["robots"]
    robots.set_defaults(run=_with_env_ids(robots.get_default("run")))
    compass = parsers["analyze compass"]
    compass.add_argument(
        "--mujoco",
        action="store_true",
        help="also walk the cycle passively in MuJoCo (guidewalk/Compass-v0) from its fixed point",
    )
    compass.set_defaults(
        run=_with_mujoco(compass.get_default("run")),
        render=_render_with_mujoco(compass.get_default("render")),
    )


def _with_mujoco(run):
    def run_with_mujoco(args: argparse.Namespace) -> dict[str, Any]:
        result = run(args)
        if args.mujoco:
            from rl.envs.compass_check import passive_mujoco_walk

            result["mujoco"] = passive_mujoco_walk(*args.analysed)
        return result

    return run_with_mujoco


def _render_with_mujoco(render):
    def render_with_mujoco(result: dict[str, Any]) -> str:
        text = render(result)
        if "mujoco" not in result:
            return text
        walk = result["mujoco"]
        width = max(map(len, walk))
        lines = [
            f"  {key.ljust(width)}  {value:.6g}"
            if isinstance(value, float)
            else f"  {key.ljust(width)}  {value}"
            for key, value in walk.items()
        ]
        return "\n".join([text, "MuJoCo passive walk:", *lines])

    return render_with_mujoco


def _with_env_ids(run):
    """`guidewalk robots` with each robot's environment id from its profile (None: not
    trainable)."""

    def run_with_env_ids(args: argparse.Namespace) -> dict[str, Any]:
        from rl.profiles import PROFILES

        result = run(args)
        for robot in result["robots"]:
            p = PROFILES.get(robot["name"])
            robot["env_id"] = p.env_id if p else None
        return result

    return run_with_env_ids
