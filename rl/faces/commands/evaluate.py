"""`guidewalk evaluate`: a trained policy's gait from many perturbed starts, judged by the
robot's gait band; for a folder of seeds, every seed's and their spread."""

from __future__ import annotations

import argparse
from typing import Any

from rl.faces.commands.policy_source import add_policy_source, required_source

__all__ = ["register", "render", "run"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    evaluate = subparsers.add_parser(
        "evaluate",
        parents=[common],
        help="a trained policy's gait from many perturbed starts, against the robot's gait band",
        description="Unassisted rollouts of a run's policy from --episodes perturbed starts "
        "(the robot profile's start noise): per episode and as medians, distance, speed, "
        "cadence, step length (also over leg length), Froude number, double support, "
        "symmetry indices, step-period CV, cost of transport and success (10 s without a fall "
        "and at least 1 m), with the verdict of the robot's gait band naming the criteria "
        "that fail. Given the folder of `train --seeds`, every seed's run from the same "
        "starts: a row of medians per seed, then the median, interquartile range and "
        "bootstrap 95 % interval over the seeds, and how many seeds fail each criterion.",
    )
    add_policy_source(evaluate, "a training run's folder, or a folder of seed<S>/ runs")
    evaluate.add_argument("--episodes", type=int, default=20, help="perturbed starts")
    evaluate.add_argument("--seed", type=int, default=0, help="seed of the first start")
    evaluate.add_argument(
        "--push",
        type=float,
        default=0.0,
        metavar="P",
        help="push the pelvis with an impulse of P N s at a random time in [2, 8] s, "
        "forward and backward in turn",
    )
    evaluate.set_defaults(run=run, render=render)
    parsers["evaluate"] = evaluate


def run(args: argparse.Namespace) -> dict[str, Any]:
    import sys

    from rl.learning.evaluation import evaluate_run, evaluate_seeds
    from rl.learning.run_dir import RunDir

    run_dir, best = required_source(args)
    options = {"episodes": args.episodes, "seed": args.seed, "best": best, "push": args.push}
    if (run_dir / RunDir.CONFIG).exists():
        return evaluate_run(run_dir, **options)
    return evaluate_seeds(
        run_dir, **options, progress=lambda message: print(message, file=sys.stderr)
    )


_EPISODE_COLUMNS = (
    ("fell", "fell", "{}"),
    ("distance", "m", "{:.2f}"),
    ("speed", "m/s", "{:.2f}"),
    ("cadence", "steps/s", "{:.2f}"),
    ("step_length", "step m", "{:.3f}"),
    ("step_length_ratio", "/leg", "{:.2f}"),
    ("symmetry_index_length", "SI len", "{:.2f}"),
    ("symmetry_index_time", "SI time", "{:.2f}"),
    ("double_support", "DS", "{:.2f}"),
    ("flight", "flight", "{:.2f}"),
    ("swing_height_ratio", "swing/leg", "{:.2f}"),
    ("interlimb_phase", "phase", "{:.2f}"),
    ("cost_of_transport", "CoT", "{:.2f}"),
)
_3D_COLUMNS = (
    ("step_width", "width m", "{:.3f}"),
    ("symmetry_index_lateral", "SI lat", "{:.2f}"),
    ("heading_drift", "yaw rad", "{:.2f}"),
    ("upright", "upright", "{:.2f}"),
)


def _evaluation_columns(robot: str) -> tuple[tuple[str, str, str], ...]:
    """The episode columns, with the lateral figures for a robot whose band judges them (3D)."""
    from rl.profiles import profile

    band = profile(robot).gait_band
    return _EPISODE_COLUMNS + (_3D_COLUMNS if band and band.step_width is not None else ())


def render(result: dict[str, Any]) -> str:
    """Every episode as a row, then the medians and the gait band's verdict; for a folder of
    seeds, `_render_seeds`."""
    if "seeds" in result:
        return _render_seeds(result)
    episodes = result["per_episode"]
    columns = _evaluation_columns(result["robot"])
    header = ["#", *(label for _, label, _ in columns)]
    rows = [header]
    for k, episode in enumerate(episodes):
        rows.append([str(k), *(f.format(episode[key]) for key, _, f in columns)])
    rows.append(["med", "", *(f.format(result[key]) for key, _, f in columns if key != "fell")])
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    lines = [
        f"{result['run']} ({result['policy']}), {result['episodes']} perturbed starts"
        + (f", push {result['push']:g} N s" if result["push"] else ""),
        *("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in rows),
        f"falls {result['falls']} of {result['episodes']}; success rate "
        f"{result['success_rate']:.0%}; Froude {result['froude']:.3f}; step-period CV "
        f"{result['step_period_cv']:.2f}",
    ]
    if result["reward_rates"]:
        rates = ", ".join(f"{name} {rate:+.2f}" for name, rate in result["reward_rates"].items())
        lines.append(f"reward per second (median): {rates}")
    if "in_band" in result:
        verdict = "in the gait band" if result["in_band"] else "outside the gait band: fails "
        lines.append(verdict + ", ".join(result["failed"]))
    return "\n".join(lines)


def _render_seeds(result: dict[str, Any]) -> str:
    """A row of medians per seed, then their median, interquartile range and bootstrap
    interval, and the band's verdict counted over the seeds."""
    columns = (
        ("success_rate", "success", "{:.0%}"),
        ("falls", "falls", "{:.0f}"),
        *(c for c in _evaluation_columns(result["robot"]) if c[0] != "fell"),
    )
    across = result["across_seeds"]
    rows = [["seed", *(label for _, label, _ in columns), "band"]]
    for seed, run in result["seeds"].items():
        verdict = "in" if run.get("in_band") else f"fails {len(run.get('failed', ()))}"
        if run["policy"] != result["policy"]:
            seed += f" ({run['policy']})"
        rows.append([seed, *(f.format(run[key]) for key, _, f in columns), verdict])
    for name, keys in (
        ("median", ("median",)),
        ("IQR", ("q25", "q75")),
        ("95% CI", ("ci_low", "ci_high")),
    ):
        cells = ("-".join(f.format(across[key][k]) for k in keys) for key, _, f in columns)
        rows.append([name, *cells, ""])
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    seeds = len(result["seeds"])
    lines = [
        f"{result['run']}: {seeds} seeds ({result['policy']}), {result['episodes']} perturbed "
        "starts each" + (f", push {result['push']:g} N s" if result["push"] else ""),
        *("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in rows),
        f"in the gait band: {result['in_band']} of {seeds} seeds",
    ]
    if result["failed"]:
        counts = ", ".join(f"{name} {n}" for name, n in result["failed"].items())
        lines.append(f"seeds failing each criterion: {counts}")
    return "\n".join(lines)
