"""Figures of the analytic core, drawn on matplotlib Figure objects (no GUI backend needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from toolbox.automaton import Automaton, get_automaton, orthant, orthant_codes, orthant_name
from toolbox.compass import CompassWalker
from toolbox.hybrid import simulate_step
from toolbox.limit_cycle import LimitCycle

__all__ = [
    "FOOT_COLOURS",
    "ORTHANT_COLOURS",
    "plot_footfalls",
    "plot_limit_cycle",
    "plot_orthant_timeline",
    "plot_phase_portrait",
    "point_markers",
]

ORTHANT_COLOURS = {"O1": "#1b9e77", "O2": "#d95f02", "O3": "#7570b3", "O4": "#e7298a"}
OUTSIDE_COLOUR = "#7f7f7f"
FOOT_COLOURS = ("#1f77b4", "#d62728")
"""Left and right foot."""
FEW_POINTS = 20
"""Curves of at most this many points draw each point as a marker."""


def point_markers(points: int) -> dict[str, object]:
    """Line options that mark each point of a curve of few `points` (a curve of one point
    drawn as a line alone shows nothing; a short run's learning curve has a few)."""
    return {"marker": "o", "markersize": 4} if points <= FEW_POINTS else {}


def plot_phase_portrait(states: np.ndarray, title: str = "", fig: Figure | None = None) -> Figure:
    """theta against dtheta for stance and swing leg, each sample coloured by its orthant."""
    fig = fig or Figure(figsize=(10, 4.5), layout="constrained")
    names = [orthant_name(orthant(x)) for x in states]
    axes = fig.subplots(1, 2)
    for ax, (angle, rate, leg) in zip(axes, ((0, 2, "stance"), (1, 3, "swing")), strict=True):
        ax.plot(states[:, angle], states[:, rate], color="0.85", lw=1, zorder=1)
        for label, mask, colour in _orthant_groups(names):
            ax.scatter(states[mask, angle], states[mask, rate], s=8, color=colour, label=label)
        ax.axhline(0, color="0.6", lw=0.6)
        ax.axvline(0, color="0.6", lw=0.6)
        ax.set_xlabel(f"theta{angle + 1} ({leg}) [rad]")
        ax.set_ylabel(f"dtheta{angle + 1} [rad/s]")
    axes[0].legend(loc="best", fontsize=8, title="orthant")
    if title:
        fig.suptitle(title)
    return fig


def _orthant_groups(names: list[str]) -> list[tuple[str, np.ndarray, str]]:
    """(label, mask, colour) for each of Q's orthants among `names`, by name, then one for all
    the orthants outside Q, which share a colour and so one legend entry."""
    groups = [
        (name, np.array([n == name for n in names]), ORTHANT_COLOURS[name])
        for name in sorted(set(names) & set(ORTHANT_COLOURS))
    ]
    outside = np.array([n not in ORTHANT_COLOURS for n in names])
    return groups + ([("outside Q", outside, OUTSIDE_COLOUR)] if outside.any() else [])


def plot_orthant_timeline(
    times: np.ndarray,
    states: np.ndarray,
    automaton: Automaton | str = "harnack",
    title: str = "",
    fig: Figure | None = None,
) -> Figure:
    """The orthant of each state against time, one row per orthant visited (Q's states first,
    by name), so that a gait shows as a staircase repeating every step and a
    fall as the point where it stops."""
    fig = fig or Figure(figsize=(9, 3.2), layout="constrained")
    ax = fig.subplots()
    automaton = get_automaton(automaton)
    names = [automaton.names_by_code[code] for code in orthant_codes(states)]
    rows = [name for name in sorted(automaton.Q) if name in names]
    rows += sorted(set(names) - set(rows))
    level = np.array([rows.index(name) for name in names])
    ax.plot(times, level, color="0.85", lw=1, drawstyle="steps-post", zorder=1)
    for row, name in enumerate(rows):
        mask = level == row
        ax.scatter(times[mask], level[mask], s=6, color=ORTHANT_COLOURS.get(name, OUTSIDE_COLOUR))
    ax.set_yticks(range(len(rows)), rows)
    ax.set(xlabel="time [s]", ylabel="orthant", title=title)
    return fig


def plot_footfalls(
    times: np.ndarray,
    contacts: np.ndarray,
    feet_x: np.ndarray,
    title: str = "",
    fig: Figure | None = None,
) -> Figure:
    """A footfall diagram: above, a bar for each foot wherever it is on the ground (a walk shows
    bars alternating with short overlaps, a shuffle both bars nearly unbroken); below, how far
    each foot is ahead of the pelvis, where the feet of a walk cross every step and those of a
    shuffle or a step-to gait keep their order. `contacts` (T, 2) and `feet_x` (T, 2) are left,
    right."""
    fig = fig or Figure(figsize=(9, 4.2), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(1, 2))
    dt = float(np.median(np.diff(times))) if len(times) > 1 else 1.0
    for leg, (name, colour) in enumerate(zip(("left", "right"), FOOT_COLOURS, strict=True)):
        down = np.asarray(contacts[:, leg], dtype=bool)
        edges = np.flatnonzero(np.diff(np.concatenate(([False], down, [False])).astype(int)))
        spans = [(times[a], (b - a) * dt) for a, b in zip(edges[::2], edges[1::2], strict=True)]
        top.broken_barh(spans, (1 - leg - 0.35, 0.7), color=colour)
        bottom.plot(times, feet_x[:, leg], color=colour, lw=1.2, label=name)
    both = np.asarray(contacts, dtype=bool).all(axis=1).mean()
    top.set_yticks((1, 0), ("left", "right"))
    top.set_ylim(-0.6, 1.6)
    top.set_title(f"{title}{' - ' if title else ''}both feet down {both:.0%} of the time")
    bottom.axhline(0.0, color="0.6", lw=0.6)
    bottom.set(xlabel="time [s]", ylabel="foot ahead of pelvis [m]")
    bottom.legend(loc="upper left", fontsize=8)
    return fig


def plot_limit_cycle(walker: CompassWalker, cycle: LimitCycle, path: str | Path) -> Path:
    """Write the phase portrait of one step of the limit cycle, heel strike drawn dashed."""
    _, states, _ = simulate_step(walker, cycle.fixed_point, max_step=0.004)
    fig = plot_phase_portrait(
        states,
        title=f"Passive limit cycle, slope {walker.slope:.4g} rad: period {cycle.period:.3f} s, "
        f"step {cycle.step_length:.3f} m, speed {cycle.speed:.3f} m/s",
    )
    for ax, (angle, rate) in zip(fig.axes, ((0, 2), (1, 3)), strict=True):
        pre, post = cycle.pre_impact, cycle.fixed_point
        ax.plot([pre[angle], post[angle]], [pre[rate], post[rate]], "k--", lw=0.8)
        ax.annotate("heel strike", (pre[angle], pre[rate]), fontsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
