"""`guidewalk robots`: the robots guidewalk knows and their degrees of freedom (the rl layer adds
the environment ids of those it can train)."""

from __future__ import annotations

import argparse
from typing import Any

from robots.registry import ROBOTS

__all__ = ["register"]


def register(
    subparsers: Any, common: argparse.ArgumentParser, parsers: dict[str, argparse.ArgumentParser]
) -> None:
    sub = subparsers.add_parser(
        "robots",
        parents=[common],
        help="list the robots with their degrees of freedom and environment ids",
    )
    sub.set_defaults(run=_list_robots, render=_render_robots)
    parsers["robots"] = sub


def _list_robots(args: argparse.Namespace) -> dict[str, Any]:
    return {
        "robots": [{"name": r.name, "dof": r.dof, "summary": r.summary} for r in ROBOTS.values()]
    }


def _render_robots(result: dict[str, Any]) -> str:
    rows = [
        (r["name"], r.get("env_id") or "-", str(r["dof"]), r["summary"]) for r in result["robots"]
    ]
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    return "\n".join(
        "  ".join(cell.ljust(width) for cell, width in zip(row[:3], widths, strict=True))
        + f"  {row[3]}"
        for row in rows
    )
