"""Gait metrics of a walk, from its heel strikes and its mechanical work.

These are what `guidewalk evaluate` reports next to distance and speed: whether left and right
steps match (Yu et al.'s symmetry index), how regular the step period is, how wide the base of
support is and whether the feet land as far out on either side (in 3D), whether the feet take
turns at all (the interlimb phase), and how much work the gait costs per weight and distance
(the cost of transport).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["Touchdown", "cost_of_transport", "interlimb_phase", "step_metrics", "symmetry_index"]


@dataclass(frozen=True)
class Touchdown:
    """A heel strike: when, which leg (0 or 1) landed, and where its foot landed (x, m); in 3D
    also the foot's and the pelvis's lateral position then (y, m)."""

    time: float
    leg: int
    foot_x: float
    foot_y: float = 0.0
    pelvis_y: float = 0.0


def symmetry_index(left: float, right: float) -> float:
    """SI = 2 |L - R| / (L + R): 0 for a symmetric gait, 2 when one side does everything."""
    total = left + right
    if total == 0.0:
        return 0.0
    return float(2.0 * abs(left - right) / abs(total))


def step_metrics(touchdowns: Sequence[Touchdown]) -> dict[str, float]:
    """Step lengths and times per landing leg, their symmetry indices, and the step period's
    coefficient of variation (std / mean). A step is the interval between two consecutive heel
    strikes, credited to the leg that lands at its end; NaN where a leg never completed one.

    In 3D: the step width, the mean lateral distance between consecutive landings (Dusing &
    Thorpe 2007's base of support), and the symmetry index of the feet's lateral distance from
    the pelvis at landing, left against right (0 in the plane, where both are 0)."""
    lengths: dict[int, list[float]] = {0: [], 1: []}
    times: dict[int, list[float]] = {0: [], 1: []}
    widths: list[float] = []
    for previous, current in itertools.pairwise(touchdowns):
        lengths[current.leg].append(current.foot_x - previous.foot_x)
        times[current.leg].append(current.time - previous.time)
        widths.append(abs(current.foot_y - previous.foot_y))
    offsets: dict[int, list[float]] = {0: [], 1: []}
    for touchdown in touchdowns:
        offsets[touchdown.leg].append(abs(touchdown.foot_y - touchdown.pelvis_y))
    all_times = times[0] + times[1]
    mean = {
        key: {leg: _mean(v) for leg, v in table.items()}
        for key, table in (("length", lengths), ("time", times), ("offset", offsets))
    }
    return {
        "steps": len(all_times),
        "step_length_left": mean["length"][0],
        "step_length_right": mean["length"][1],
        "step_time_left": mean["time"][0],
        "step_time_right": mean["time"][1],
        "symmetry_index_length": symmetry_index(mean["length"][0], mean["length"][1]),
        "symmetry_index_time": symmetry_index(mean["time"][0], mean["time"][1]),
        "step_width": _mean(widths),
        "symmetry_index_lateral": symmetry_index(mean["offset"][0], mean["offset"][1]),
        "step_period_cv": (
            float(np.std(all_times) / np.mean(all_times)) if len(all_times) >= 2 else float("nan")
        ),
    }


def interlimb_phase(left: Sequence[float], right: Sequence[float]) -> float:
    """Median over the left foot's strides of when the right foot lands within them, as a share
    of the stride: 0.5 when the feet take turns evenly, 0 (or near 1) when they land together.

    `left` and `right` are each foot's landing times (s), ascending, a landing being the start
    of a contact, not a heel strike of the gait phase: a two-footed hop alternates the gait
    phase's stance leg at every hop, so its heel strikes pass for an even walk (symmetric steps
    at a steady cadence), while its feet land together. The phase of Clark et al. 1988 and of
    Plotnik et al. 2007's phase coordination index; NaN without a stride holding a right
    landing."""
    right_times = np.asarray(right, dtype=float)
    phases = []
    for start, end in itertools.pairwise(left):
        inside = right_times[(right_times >= start) & (right_times < end)]
        if inside.size:
            phases.append((inside[0] - start) / (end - start))
    return float(np.median(phases)) if phases else float("nan")


def cost_of_transport(work: float, mass: float, distance: float, gravity: float = 9.81) -> float:
    """Dimensionless cost of transport, work / (m g d); infinite when the walker went nowhere."""
    if distance <= 0.0:
        return float("inf")
    return float(work / (mass * gravity * distance))


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else float("nan")
