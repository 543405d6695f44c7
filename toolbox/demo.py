"""The main job until training exists: the passive gait, its stability, and the automaton check."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from toolbox.automaton import get_automaton
from toolbox.compass import CompassWalker
from toolbox.limit_cycle import find_limit_cycle
from toolbox.plots import plot_limit_cycle
from toolbox.validation import describe_validation, validate_automaton

__all__ = ["render_demo", "run_demo"]

DEMO_PRESET = "goswami"
DEMO_SLOPE = 0.0525


def run_demo(out: Path) -> dict[str, Any]:
    """Find the goswami gait, draw its phase portrait and validate both automaton variants."""
    walker = CompassWalker(DEMO_PRESET, DEMO_SLOPE)
    cycle = find_limit_cycle(walker)
    figure = plot_limit_cycle(walker, cycle, Path(out) / "limit_cycle.png")
    checks = {
        name: validate_automaton(walker, get_automaton(name), cycle=cycle).summary()
        for name in ("paper", "corrected")
    }
    return {
        "model": {"params": DEMO_PRESET, "slope": DEMO_SLOPE},
        "limit_cycle": cycle.summary(),
        "automaton": {
            name: {
                "orbit_orthants": check["orbit_orthants"],
                "reset": check["reset"],
                "violations": check["violations"],
            }
            for name, check in checks.items()
        },
        "figure": str(figure),
    }


def render_demo(result: dict[str, Any]) -> str:
    cycle = result["limit_cycle"]
    lines = [
        f"guidewalk demo: the {result['model']['params']} compass walker on a "
        f"{result['model']['slope']} rad slope",
        "",
        "Passive limit cycle (post-impact state theta1, theta2, dtheta1, dtheta2):",
        "  " + ", ".join(f"{v:+.5f}" for v in cycle["fixed_point"]),
        f"  period {cycle['period']:.4f} s, step {cycle['step_length']:.4f} m, "
        f"speed {cycle['speed']:.4f} m/s",
        "  Floquet multipliers |lambda|: "
        + ", ".join(f"{abs(complex(re, im)):.4f}" for re, im in cycle["floquet_multipliers"])
        + f" -> {'stable' if cycle['stable'] else 'unstable'}",
        "",
    ]
    for name, check in result["automaton"].items():
        lines += describe_validation({"automaton": name, **check})
    lines += ["", f"Figure: {result['figure']}"]
    return "\n".join(lines)
