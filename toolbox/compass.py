"""Compass-walker dynamics in single support and at heel strike, computed by Pinocchio.

The Pinocchio model is the floating walker of `robots.compass` (q = hip x, hip z, leg a, leg b).
Single support pins the stance foot: the hip then follows the stance angle, q = phi(theta), and
the reduced dynamics are the floating ones projected onto that constraint,
M(theta) = J^T M_f J and h = J^T rnea(q, v, Jdot theta'), with J = dphi/dtheta. Heel strike is a
plastic impact at the swing foot computed on the floating model, so both phases come from one
model and its invariants can be checked with Pinocchio's own energy and momentum functions.

Leg a is always the stance leg in the reduced coordinates; the legs swap at every heel strike.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from robots.compass import CompassParams, compass_description, compass_params
from toolbox.symbolic import SymbolicDynamics

__all__ = ["HARNACK_PASSIVE_PERIOD", "HARNACK_PASSIVE_STEP", "CompassWalker", "ImpactResult"]

HARNACK_PASSIVE_STEP = 0.5895
"""Step length (m) of Harnack's walker's passive limit cycle down a 0.07 rad slope
(`guidewalk analyze compass --params harnack --slope 0.07`), the gait the virtual-gravity
baseline emulates on the level."""
HARNACK_PASSIVE_PERIOD = 0.7485
"""Step period (s) of the same cycle."""


@dataclass(frozen=True)
class ImpactResult:
    """Heel strike: the post-impact state (legs swapped) and what the impulse did."""

    post: np.ndarray
    """State after impact in the new stance/swing roles."""
    impulse: np.ndarray
    """Impulse (x, z) on the new stance foot, N s."""
    trailing_foot_velocity: np.ndarray
    """Velocity (x, z) of the old stance foot just after impact; z >= 0 means it lifts off."""


class CompassWalker:
    """The compass walker on a slope: dynamics, energy, guard and impact map.

    Parameters
    ----------
    params
        A `CompassParams` or the name of a preset ("goswami", "harnack").
    slope
        Ground slope gamma in [0, pi/2), descending towards +x.
    """

    def __init__(self, params: CompassParams | str = "goswami", slope: float = 0.0) -> None:
        self.params = compass_params(params) if isinstance(params, str) else params
        if not (np.isfinite(slope) and 0.0 <= slope < np.pi / 2):
            raise ValueError(f"slope must lie in [0, pi/2) rad, got {slope}")
        self.slope = float(slope)
        self.model = compass_description(self.params).pinocchio_model()
        self.data = self.model.createData()
        self._foot = {leg: self.model.getFrameId(f"foot_{leg}") for leg in "ab"}

    # Coordinates -------------------------------------------------------------------------
    def floating_state(self, x: np.ndarray, foot: tuple[float, float] = (0.0, 0.0)) -> tuple:
        """(q, v) of the floating model with leg a in stance and its foot at `foot` (x, z)."""
        th1, th2, dth1, dth2 = x
        hip, _, _ = _pinned_hip(th1, dth1, self.params.leg_length, np.sin, np.cos)
        q = np.array([foot[0] + hip[0], foot[1] + hip[1], th1, th2])
        return q, self._constraint_jacobian(th1) @ np.array([dth1, dth2])

    def _constraint_jacobian(self, th1: float) -> np.ndarray:
        _, dhip, _ = _pinned_hip(th1, 0.0, self.params.leg_length, np.sin, np.cos)
        return np.array([[dhip[0], 0.0], [dhip[1], 0.0], [1.0, 0.0], [0.0, 1.0]])

    # Single support ----------------------------------------------------------------------
    def mass_matrix(self, theta: np.ndarray) -> np.ndarray:
        """M(theta), 2x2, in (theta1, theta2)."""
        q, _ = self.floating_state(np.array([theta[0], theta[1], 0.0, 0.0]))
        jac = self._constraint_jacobian(theta[0])
        return jac.T @ self._full_mass_matrix(q) @ jac

    def bias(self, x: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity terms h(theta, dtheta), so that M theta'' + h = tau."""
        q, v = self.floating_state(x)
        _, _, ddhip = _pinned_hip(x[0], x[2], self.params.leg_length, np.sin, np.cos)
        jdot_v = np.array([ddhip[0], ddhip[1], 0.0, 0.0])
        return self._constraint_jacobian(x[0]).T @ pin.rnea(self.model, self.data, q, v, jdot_v)

    def gravity(self, theta: np.ndarray) -> np.ndarray:
        return self.bias(np.array([theta[0], theta[1], 0.0, 0.0]))

    def dynamics(self, x: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
        """State derivative in single support; `tau` are generalised forces on (theta1, theta2)."""
        x = np.asarray(x, dtype=float)
        rhs = -self.bias(x) if tau is None else np.asarray(tau, dtype=float) - self.bias(x)
        accel = np.linalg.solve(self.mass_matrix(x[:2]), rhs)
        return np.concatenate([x[2:], accel])

    def _full_mass_matrix(self, q: np.ndarray) -> np.ndarray:
        mass = pin.crba(self.model, self.data, q)
        return np.triu(mass) + np.triu(mass, 1).T

    def symbolic_flow(self, controller: Callable[[ca.SX], ca.SX] | None = None) -> ca.Function:
        """CasADi Function x -> dx/dt of single support, from the symbolic floating model.

        `controller` maps the symbolic state to generalised forces on (theta1, theta2), for the
        closed loop; None is the passive walker.
        """
        dynamics = SymbolicDynamics(self.model)
        x = ca.SX.sym("x", 4)
        hip, dhip, ddhip = _pinned_hip(x[0], x[2], self.params.leg_length, ca.sin, ca.cos)
        q = ca.vertcat(hip[0], hip[1], x[0], x[1])
        jac = ca.blockcat([[dhip[0], 0], [dhip[1], 0], [1, 0], [0, 1]])
        v = jac @ x[2:]
        mass = jac.T @ dynamics.mass_matrix(q) @ jac
        bias = jac.T @ dynamics.inverse_dynamics(q, v, ca.vertcat(ddhip[0], ddhip[1], 0, 0))
        tau = controller(x) if controller is not None else ca.SX.zeros(2)
        return ca.Function(
            "flow", [x], [ca.vertcat(x[2:], ca.solve(mass, tau - bias))], ["x"], ["dx"]
        )

    # Energy and momentum -----------------------------------------------------------------
    def energy(self, x: np.ndarray) -> tuple[float, float]:
        """(kinetic, potential) energy in J; potential is zero with the stance foot at z = 0."""
        q, v = self.floating_state(x)
        kinetic = pin.computeKineticEnergy(self.model, self.data, q, v)
        potential = pin.computePotentialEnergy(self.model, self.data, q)
        return float(kinetic), float(potential)

    def angular_momentum(self, q: np.ndarray, v: np.ndarray, point: np.ndarray) -> float:
        """Angular momentum about the y axis through `point` (x, z) of the floating model."""
        momentum = pin.computeCentroidalMomentum(self.model, self.data, q, v)
        com = self.data.com[0]
        offset = com - np.array([point[0], 0.0, point[1]])
        return float((momentum.angular + np.cross(offset, momentum.linear))[1])

    # Heel strike -------------------------------------------------------------------------
    def swing_foot(self, theta: np.ndarray) -> np.ndarray:
        """Swing-foot position (x, z) relative to the stance foot."""
        length = self.params.leg_length
        th1, th2 = theta[0], theta[1]
        return length * np.array([np.sin(th2) - np.sin(th1), np.cos(th1) - np.cos(th2)])

    def foot_clearance(self, theta: np.ndarray) -> float:
        """Height of the swing foot above the slope, measured vertically (m).

        It factors as 2 l sin((th2 - th1)/2) sin((th1 + th2)/2 + gamma) / cos(gamma): zero when
        the legs coincide (mid-stance scuffing) or when they stand symmetric about the slope
        normal (heel strike).
        """
        dx, dz = self.swing_foot(theta)
        return float(dz + dx * np.tan(self.slope))

    def guard(self, x: np.ndarray) -> float:
        """Heel-strike guard: crosses zero downward exactly at heel strike, never at scuffing.

        max(theta1 + theta2 + 2 gamma, theta1 - theta2): the first term vanishes when the legs
        are symmetric about the slope normal, the second keeps the guard positive while the
        swing foot is behind the stance foot, so mid-stance scuffing is ignored.
        """
        return float(max(x[0] + x[1] + 2.0 * self.slope, x[0] - x[1]))

    def impact(self, x_minus: np.ndarray) -> ImpactResult:
        """Plastic heel strike at the swing foot; the legs swap roles.

        The swing foot's velocity is cancelled by the impulse that conserves the floating
        model's momentum about it: v+ = v- - M^-1 J^T (J M^-1 J^T)^-1 J v-.
        """
        q, v = self.floating_state(x_minus)
        mass = self._full_mass_matrix(q)
        jac_b = self._foot_jacobian(q, "b")
        minv_jt = np.linalg.solve(mass, jac_b.T)
        impulse = np.linalg.solve(jac_b @ minv_jt, -jac_b @ v)
        v_plus = v + minv_jt @ impulse
        post = np.array([q[3], q[2], v_plus[3], v_plus[2]])
        trailing = self._foot_jacobian(q, "a") @ v_plus
        return ImpactResult(post=post, impulse=impulse, trailing_foot_velocity=trailing)

    def _foot_jacobian(self, q: np.ndarray, leg: str) -> np.ndarray:
        """Rows x and z of the foot's world-aligned linear Jacobian."""
        jac = pin.computeFrameJacobian(
            self.model, self.data, q, self._foot[leg], pin.LOCAL_WORLD_ALIGNED
        )
        return jac[[0, 2], :]

    def post_impact_state(self, theta1: float, dtheta1: float, dtheta2: float) -> np.ndarray:
        """A state on the post-impact section: legs symmetric about the slope normal."""
        return np.array([theta1, -theta1 - 2.0 * self.slope, dtheta1, dtheta2])


def _pinned_hip(th1, dth1, length: float, sin: Callable, cos: Callable) -> tuple:
    """Hip position relative to the pinned stance foot, its derivative in theta1, and its
    acceleration when theta1'' = 0; `sin` and `cos` are numpy's or CasADi's."""
    return (
        (-length * sin(th1), length * cos(th1)),
        (-length * cos(th1), -length * sin(th1)),
        (length * sin(th1) * dth1**2, -length * cos(th1) * dth1**2),
    )
