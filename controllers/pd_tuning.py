"""PD gains of the parent system, chosen with CasADi (Opti + IPOPT) to meet stated specifications.

Each assisted axis is a unit loop: a position loop (height, lateral position, roll, pitch, yaw)
whose plant is the body's mass (or inertia) 1/(m s^2), or the propulsion loop on forward velocity
whose plant is 1/(m s); the controller is u = kp e + kd de/dt. The softest gains (smallest kp) that
meet the damping ratio, the settling time, the force limit and the sag limit are chosen, because
the parent system should help no more than the specification asks. The settling time is
constrained through the slowest closed-loop pole and then calibrated against python-control's
step_info of the exact loop (the PD zero makes the two differ), so the achieved figures reported
are python-control's.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Literal

import casadi as ca
import control as ct
import numpy as np

from toolbox.errors import GuidewalkError

__all__ = [
    "AXIS_DEFAULTS",
    "InfeasibleSpecification",
    "LoopSpec",
    "TunedAxis",
    "closed_loop",
    "tune_axis",
]

LoopKind = Literal["position", "velocity"]
SETTLING_BAND = 0.02
"""The 2 % band of python-control's step_info."""


class InfeasibleSpecification(GuidewalkError):
    """No gains meet the specification; the message names the constraints that bind."""


@dataclass(frozen=True)
class LoopSpec:
    """What one assistance loop must achieve."""

    settling_time: float = 1.0
    """2 % settling time of the closed loop's step response (s)."""
    damping_ratio: float = 1.0
    """Damping ratio of the closed-loop poles (position loops; ignored for velocity loops)."""
    max_force_fraction: float = 1.0
    """Largest force, as a share of body weight (torque: of weight times CoM height), that the
    loop may apply when the error equals `reference_error`."""
    reference_error: float = 0.05
    """The error the force limit is stated for (m, rad or m/s)."""
    max_sag: float | None = None
    """Largest static deflection (m) under `sag_load`; None for no sag limit."""
    sag_load: float = 0.25
    """Share of body weight the loop must carry with at most `max_sag` of deflection."""

    def __post_init__(self) -> None:
        for name in (
            "settling_time",
            "damping_ratio",
            "max_force_fraction",
            "reference_error",
            "sag_load",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite, got {value}")
        if self.max_sag is not None and not self.max_sag > 0:
            raise ValueError(f"max_sag must be positive, got {self.max_sag}")


AXIS_DEFAULTS: dict[str, tuple[LoopKind, LoopSpec]] = {
    # Hold the pelvis at standing height: stiff enough to carry a quarter of the body weight
    # within 2 cm, as a parent's hands do, well damped.
    "height": ("position", LoopSpec(settling_time=0.5, max_sag=0.02, max_force_fraction=1.0)),
    "lateral": ("position", LoopSpec(settling_time=1.0, max_force_fraction=0.5)),
    "roll": ("position", LoopSpec(settling_time=0.5, reference_error=0.1, max_force_fraction=0.5)),
    "pitch": ("position", LoopSpec(settling_time=0.5, reference_error=0.1, max_force_fraction=0.5)),
    # Turn the pelvis back to face +x within a second (the softest such gains: on the infant
    # 1 % of the torque scale at the 3D band's heading drift of 0.3 rad).
    "yaw": ("position", LoopSpec(settling_time=1.0, reference_error=0.3, max_force_fraction=0.5)),
    # Pull forward towards the walking speed, gently: a parent leads, the child walks.
    "forward": (
        "velocity",
        LoopSpec(settling_time=1.5, reference_error=0.5, max_force_fraction=0.3),
    ),
}
"""Per axis: the loop kind and the default specification."""


@dataclass(frozen=True)
class TunedAxis:
    """Gains of one axis, the plant they were tuned for, and what python-control measures."""

    name: str
    loop: LoopKind
    mass: float
    """Mass (kg) or, for roll, pitch and yaw, inertia (kg m^2) of the plant."""
    kp: float
    kd: float
    spec: LoopSpec
    weight: float
    """Body weight (N), or weight times CoM height (N m) for rotational axes: the force scale."""
    achieved: dict[str, float] = field(default_factory=dict)

    def summary(self) -> dict[str, object]:
        return {
            "kp": self.kp,
            "kd": self.kd,
            "mass": self.mass,
            "loop": self.loop,
            "spec": asdict(self.spec),
            "achieved": dict(self.achieved),  # a copy: tunings are cached (`tune_axis`)
        }


def closed_loop(loop: LoopKind, mass: float, kp: float, kd: float) -> ct.TransferFunction:
    """Unity feedback of kp + kd s around 1/(mass s^2) (position) or 1/(mass s) (velocity)."""
    plant = ct.tf([1.0], [mass, 0.0, 0.0] if loop == "position" else [mass, 0.0])
    return ct.feedback(ct.tf([kd, kp], [1.0]) * plant, 1)


@functools.cache
def tune_axis(
    name: str, loop: LoopKind, mass: float, weight: float, spec: LoopSpec, bisections: int = 30
) -> TunedAxis:
    """Softest PD gains meeting `spec`; raises InfeasibleSpecification naming what binds.

    Cached: the same plant and specification tune to the same gains, and each learner of a
    batch of seeds (a robot's six axes, about 6 s in 3D) and most tests ask again.

    The settling constraint is imposed as a pole decay rate; the rate is then bisected until
    python-control's 2 % settling time of the exact loop just meets the specification (it is
    a step function of the gains for underdamped loops, so a bound from the poles alone would
    be either loose or violated).
    """
    if not (mass > 0 and weight > 0):
        raise ValueError(f"axis {name}: mass and weight must be positive, got {mass}, {weight}")

    def attempt(decay: float) -> tuple[float, float, dict[str, float]]:
        kp, kd = _solve(name, loop, mass, weight, spec, decay)
        return kp, kd, _achieved(loop, mass, kp, kd, weight, spec)

    def meets(achieved: dict[str, float]) -> bool:
        return achieved["settling_time"] <= spec.settling_time * (1 + 1e-4)

    low = high = math.log(1.0 / SETTLING_BAND) / spec.settling_time
    best = attempt(high)
    while not meets(best[2]):  # raise the decay until the exact loop settles in time
        low, high = high, 2.0 * high
        best = attempt(high)
    if low == high:  # met at once: lower the decay until it no longer is, or others bind
        for _ in range(6):
            low /= 2.0
            if not meets(attempt(low)[2]):
                break
    for _ in range(bisections):
        if high - low <= 1e-4 * high:
            break
        middle = 0.5 * (low + high)
        trial = attempt(middle)
        if meets(trial[2]):
            high, best = middle, trial
        else:
            low = middle
    kp, kd, achieved = best
    return TunedAxis(name, loop, mass, kp, kd, spec, weight, achieved)


def _solve(
    name: str, loop: LoopKind, mass: float, weight: float, spec: LoopSpec, decay: float
) -> tuple[float, float]:
    """min kp subject to the specification, with one slack per inequality so that an
    infeasible specification still solves and its positive slacks name the binding limits."""
    opti = ca.Opti()
    kp, kd = opti.variable(), opti.variable()
    limits = _inequalities(loop, mass, weight, spec, decay, kp, kd)
    slacks = opti.variable(len(limits))
    opti.subject_to(slacks >= 0)
    opti.subject_to(kp >= 1e-9)
    opti.subject_to(kd >= 0)
    for (_, lhs, rhs), slack in zip(limits, ca.vertsplit(slacks), strict=True):
        opti.subject_to(lhs <= rhs + slack * ca.fabs(rhs) + slack)
    if loop == "position":
        opti.subject_to(kd == 2.0 * spec.damping_ratio * ca.sqrt(kp * mass))
    scale = weight / spec.reference_error
    opti.minimize(kp / scale + kd / (scale * spec.settling_time) + 1e6 * ca.sum1(slacks))
    opti.set_initial(kp, scale)
    opti.set_initial(kd, 2.0 * math.sqrt(scale * mass))
    opti.set_initial(slacks, 0)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    try:
        solution = opti.solve()
    except RuntimeError as exc:
        raise InfeasibleSpecification(f"axis {name}: IPOPT failed ({exc})") from exc
    slack_values = np.atleast_1d(solution.value(slacks))
    if np.any(slack_values > 1e-6):
        # What had to give, and what held it there: the violated limits and the active ones.
        binding = [
            label
            for (label, lhs, rhs), slack in zip(limits, slack_values, strict=True)
            if slack > 1e-6 or _active(solution.value(lhs), solution.value(rhs))
        ]
        raise InfeasibleSpecification(
            f"axis {name}: the specification cannot be met; binding: "
            f"{' versus '.join(dict.fromkeys(binding))}"
        )
    return float(solution.value(kp)), float(solution.value(kd))


def _active(lhs: float, rhs: float) -> bool:
    return abs(lhs - rhs) <= 1e-6 * max(1.0, abs(rhs))


def _inequalities(
    loop: LoopKind, mass: float, weight: float, spec: LoopSpec, decay: float, kp, kd
) -> list[tuple[str, ca.MX, float]]:
    """(label, lhs, rhs) with lhs <= rhs for each limit of the specification.

    Settling: every closed-loop pole has real part <= -decay, i.e. the characteristic
    polynomial shifted by decay is Hurwitz; for m s^2 + kd s + kp that is kd > 2 m decay and
    m decay^2 - kd decay + kp > 0, for (m + kd) s + kp it is kp > decay (m + kd).
    """
    settling = f"settling time {spec.settling_time:g} s"
    force = (
        f"force limit {spec.max_force_fraction:g} x weight at {spec.reference_error:g} error",
        spec.max_force_fraction * weight,
    )
    if loop == "velocity":
        return [
            (settling, decay * (mass + kd), kp),
            (force[0], kp * mass * spec.reference_error / (mass + kd), force[1]),
        ]
    limits = [
        (settling, 2 * mass * decay, kd),
        (settling, kd * decay - mass * decay**2, kp),
        (force[0], kp * spec.reference_error, force[1]),
    ]
    if spec.max_sag is not None:
        limits.append(
            (
                f"sag limit {spec.max_sag:g} m under {spec.sag_load:g} x weight",
                spec.sag_load * weight / spec.max_sag,
                kp,
            )
        )
    return limits


def _achieved(
    loop: LoopKind, mass: float, kp: float, kd: float, weight: float, spec: LoopSpec
) -> dict[str, float]:
    """python-control's step_info of the loop, its damping, and the peak force at the
    reference error (the response to an initial error, where no derivative kick exists)."""
    system = closed_loop(loop, mass, kp, kd)
    info = ct.step_info(system, SettlingTimeThreshold=SETTLING_BAND)
    _, zeta, _ = ct.damp(system, doprint=False)
    return {
        "settling_time": float(info["SettlingTime"]),
        "rise_time": float(info["RiseTime"]),
        "overshoot": float(info["Overshoot"]),
        "damping_ratio": float(np.min(zeta)),
        "max_force_fraction": _peak_force(loop, mass, kp, kd, spec.reference_error) / weight,
    }


def _peak_force(loop: LoopKind, mass: float, kp: float, kd: float, error: float) -> float:
    """Largest |u| when the loop starts with the given error and no error rate."""
    if loop == "velocity":  # (m + kd) e' = -kp e, so u = kp e + kd e' = kp m e / (m + kd)
        return kp * mass * error / (mass + kd)
    a = np.array([[0.0, 1.0], [-kp / mass, -kd / mass]])
    response = ct.initial_response(ct.ss(a, np.zeros((2, 1)), [[-kp, -kd]], 0), X0=[error, 0.0])
    return float(np.max(np.abs(response.outputs)))


def with_overrides(spec: LoopSpec, **overrides: float | None) -> LoopSpec:
    """`spec` with the given fields replaced, ignoring those left as None."""
    return replace(spec, **{k: v for k, v in overrides.items() if v is not None})
