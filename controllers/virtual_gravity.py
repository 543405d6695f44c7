"""Virtual-gravity walking (Asano et al.) for the compass walker, actuated as Harnack et al.'s.

On level ground the actuators add the generalised forces that a gravity field tilted by a virtual
slope phi would add: a horizontal field g tan(phi) acting on every point mass, so that the total
field is g / cos(phi) tilted by phi and the walker walks as the passive one does down a slope phi.
The forces are tau = M_total g tan(phi) (d x_com / d theta)^T, with the centre-of-mass Jacobian
taken from the walker's Pinocchio model (the floating model, with the stance foot pinned).

Actuation (Harnack et al.): tau = S u with S = [[1, 1], [0, -1]]; u1 is an ankle torque on the
stance leg against the ground, u2 a hip torque between the legs. In guidewalk's convention
(angles from the world vertical, positive with the foot ahead of the hip) the hip torque does
virtual work u2 (dtheta1 - dtheta2), hence the column (1, -1), and u <= 0 drives the walker
forward: tau1 = u1 + u2 < 0 tips the stance leg forward (the hip's x, -l sin(theta1), grows as
theta1 falls) and tau2 = -u2 > 0 swings the swing foot forward (+x). S is its own inverse.

Sign of the virtual slope: positive descends towards +x, as `CompassWalker.slope` does. Harnack
et al. write their virtual slope as -0.07 rad in their own sign; it is 0.07 rad here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from robots.compass import HARNACK_START, HARNACK_TORQUE_RANGE
from toolbox.compass import CompassWalker
from toolbox.hybrid import Controller, simulate

__all__ = [
    "ACTUATION",
    "HARNACK_START",
    "HARNACK_TORQUE_RANGE",
    "VirtualGravityController",
    "Walk",
    "walk_distance_10s",
]

ACTUATION = np.array([[1.0, 1.0], [0.0, -1.0]])
"""S: generalised forces on (theta1, theta2) from (ankle torque u1, hip torque u2)."""


class VirtualGravityController:
    """Asano's virtual gravity on the compass walker, clipped to the actuators' range.

    Parameters
    ----------
    walker
        The walker the forces are computed for (its Pinocchio model and gravity g).
    virtual_slope
        phi (rad), positive descending towards +x; 0.07 is Harnack et al.'s "-0.07".
    u_range
        (low, high) bounds of both actuator torques (N m).
    """

    def __init__(
        self,
        walker: CompassWalker,
        virtual_slope: float = 0.07,
        u_range: Sequence[float] = HARNACK_TORQUE_RANGE,
    ) -> None:
        if not (np.isfinite(virtual_slope) and abs(virtual_slope) < np.pi / 2):
            raise ValueError(f"virtual_slope must lie in (-pi/2, pi/2) rad, got {virtual_slope}")
        low, high = (float(v) for v in u_range)
        if not (np.isfinite(low) and np.isfinite(high) and low <= high):
            raise ValueError(f"u_range must be finite with low <= high, got {u_range}")
        self.walker = walker
        self.virtual_slope = float(virtual_slope)
        self.u_range = (low, high)
        self._data = walker.model.createData()
        self._field = walker.params.total_mass * walker.params.g * np.tan(self.virtual_slope)

    def virtual_forces(self, x: np.ndarray) -> np.ndarray:
        """Generalised forces of the virtual field on (theta1, theta2), before actuator limits.

        The columns of the constraint Jacobian are the floating model's velocities for unit
        leg rates, so only the public `floating_state` is needed.
        """
        th1, th2 = float(x[0]), float(x[1])
        q, v1 = self.walker.floating_state(np.array([th1, th2, 1.0, 0.0]))
        _, v2 = self.walker.floating_state(np.array([th1, th2, 0.0, 1.0]))
        com_x = pin.jacobianCenterOfMass(self.walker.model, self._data, q)[0]
        return self._field * np.array([com_x @ v1, com_x @ v2])

    def actuator_torques(self, x: np.ndarray) -> np.ndarray:
        """(u1, u2) = S^-1 tau, clipped to `u_range` (N m): what the MuJoCo env's action encodes."""
        return np.clip(ACTUATION @ self.virtual_forces(x), *self.u_range)

    def __call__(self, _t: float, x: np.ndarray) -> np.ndarray:
        """Generalised forces S u actually applied, for `toolbox.hybrid.simulate`."""
        return ACTUATION @ self.actuator_torques(x)


@dataclass(frozen=True)
class Walk:
    """How far a controlled walker got."""

    hip_distance: float
    """Forward travel of the hip (m)."""
    foot_distance: float
    """Stance-foot x at the end (m): Harnack et al.'s "final distance"."""
    steps: int
    """Heel strikes."""
    fell: bool
    duration: float
    """Time walked (s): the episode's length unless the walker fell."""

    def as_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)


def walk_distance_10s(
    controller: Controller,
    walker: CompassWalker | None = None,
    x0: Sequence[float] = HARNACK_START,
    duration: float = 10.0,
    control_period: float = 0.01,
) -> Walk:
    """Harnack et al.'s benchmark on the analytic hybrid model: a 10-s episode from their start
    state with the controller sampled and held every 0.01 s, on the flat harnack walker unless
    `walker` says otherwise."""
    walker = walker or CompassWalker("harnack")
    trajectory = simulate(
        walker,
        np.asarray(x0, dtype=float),
        duration=duration,
        controller=controller,
        control_period=control_period,
    )
    return Walk(
        hip_distance=trajectory.distance,
        foot_distance=float(trajectory.steps[-1].foot[0]),
        steps=len(trajectory.impacts),
        fell=trajectory.fell,
        duration=float(trajectory.steps[-1].t[-1]),
    )
