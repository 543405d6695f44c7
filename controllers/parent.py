"""The parent system: PD forces on the pelvis that hold it up and upright and lead it forward.

Balance holds the pelvis (the hip, for the compass walker) at its standing height and, for 3D
robots, at its lateral position and upright. Propulsion leads: it drives the forward velocity
towards a walking speed, optionally ramped up from rest, and turns a 3D robot's pelvis back to
face +x, as a parent leading by the hands sets the pace and the direction. Each axis is
u = strength * (kp e + kd de/dt) with the gains of `tune_parent`, and the assistance vector
x = (balance, propulsion) scales them: 1 is the tuned help, 0 none. This is what a curriculum
withdraws. A deadband on the balance axes makes the parent a spotter: it leaves the body alone
near upright and only catches it when it falls.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from controllers.assistance import BodyState
from controllers.pd_tuning import AXIS_DEFAULTS, LoopSpec, TunedAxis, tune_axis, with_overrides
from robots.description import RobotDescription
from robots.registry import get_robot

__all__ = [
    "BodyProperties",
    "ParentSystem",
    "body_properties",
    "check_deadband",
    "parent_axes",
    "tune_parent",
]

BALANCE_AXES = ("height", "lateral", "roll", "pitch")
ROTATIONAL_AXES = ("roll", "pitch", "yaw")


@dataclass(frozen=True)
class BodyProperties:
    """What the parent's gains are tuned for, as Pinocchio computes it at the standing pose."""

    mass: float
    com_height: float
    standing_height: float
    """Height of the pelvis origin when standing (m): the balance target."""
    inertia: tuple[float, float, float]
    """Centroidal roll, pitch and yaw inertia (kg m^2)."""
    gravity: float


def body_properties(robot: str, description: RobotDescription | None = None) -> BodyProperties:
    """Mass, CoM height, pelvis height and centroidal inertia of a robot standing.

    `description` replaces the registry's default one, e.g. the compass walker with the
    parameters its environment was built with (the registry's compass is Goswami's 20-kg
    walker; the environment's default is Harnack's 2-kg one)."""
    entry = get_robot(robot)
    description = description or entry.description()
    model = description.pinocchio_model()
    data = model.createData()
    q = entry.standing_configuration(description)
    pin.ccrba(model, data, q, np.zeros(model.nv))
    pin.framesForwardKinematics(model, data, q)
    inertia = data.Ig.inertia
    return BodyProperties(
        mass=float(data.Ig.mass),
        com_height=float(data.com[0][2]),
        standing_height=float(data.oMf[model.getFrameId(entry.pelvis, pin.BODY)].translation[2]),
        inertia=(float(inertia[0, 0]), float(inertia[1, 1]), float(inertia[2, 2])),
        gravity=float(np.linalg.norm(model.gravity.linear)),
    )


def parent_axes(robot: str) -> tuple[str, ...]:
    """The axes the parent can push along, from the root's joints: a free pelvis gets all, a
    planar one (x, z, pitch) height, pitch and forward, a hip that only slides height and
    forward."""
    kinds = [joint.kind for joint in get_robot(robot).description().bodies[0].joints]
    if "free" in kinds:
        return ("height", "lateral", "roll", "pitch", "yaw", "forward")
    if "hinge" in kinds:
        return ("height", "pitch", "forward")
    return ("height", "forward")


def check_deadband(deadband: Mapping[str, float], axes: tuple[str, ...]) -> dict[str, float]:
    """`deadband` as floats; ValueError for an axis not among the balance axes of `axes` (a
    robot's `parent_axes`) or a band that is negative or not finite."""
    balance = [axis for axis in axes if axis in BALANCE_AXES]
    checked = {}
    for axis, band in deadband.items():
        if axis not in balance:
            raise ValueError(f"deadband on {axis!r}: the parent balances {', '.join(balance)} here")
        checked[axis] = float(band)
        if not (math.isfinite(checked[axis]) and checked[axis] >= 0.0):
            raise ValueError(f"the {axis} deadband must be finite and >= 0, got {band}")
    return checked


def tune_parent(
    robot: str,
    specs: Mapping[str, LoopSpec] | None = None,
    *,
    description: RobotDescription | None = None,
    **overrides: float | None,
) -> dict[str, TunedAxis]:
    """Tune every axis of the robot's parent system.

    Parameters
    ----------
    specs
        Per-axis specifications replacing `AXIS_DEFAULTS`.
    description
        The robot's description if not the registry's default (see `body_properties`): the
        gains are tuned for its mass and inertia.
    overrides
        Fields of LoopSpec (settling_time=..., damping_ratio=..., max_force_fraction=...) applied
        to every axis, as the command line's options are.
    """
    body = body_properties(robot, description)
    weight = body.mass * body.gravity
    tuned = {}
    for axis in parent_axes(robot):
        loop, spec = AXIS_DEFAULTS[axis]
        spec = with_overrides((specs or {}).get(axis, spec), **overrides)
        rotational = axis in ROTATIONAL_AXES
        mass = body.inertia[ROTATIONAL_AXES.index(axis)] if rotational else body.mass
        scale = weight * body.com_height if rotational else weight
        tuned[axis] = tune_axis(axis, loop, mass, scale, spec)
    return tuned


class ParentSystem:
    """The parent's hands on the pelvis: an `Assistance` for the environments' hook.

    Parameters
    ----------
    gains
        Tuned axes (from `tune_parent`); axes left out get no help.
    standing_height, lateral_target
        Balance targets (m).
    target_speed
        Walking speed the propulsion leads towards (m/s).
    ramp_time
        Seconds over which the target speed rises from 0 (0: a step).
    strength
        The assistance vector x = (balance, propulsion).
    support_only
        Balance only holds the pelvis up: the height axis pushes upwards, and only while the
        pelvis is below `standing_height` (then the target is the lowest height the parent lets
        it sag to, e.g. a walking hip height), never down; False is a two-sided PD hold.
    deadband
        Per balance axis ("height", "lateral" in m; "roll", "pitch" in rad of the pelvis's
        lean), the error the parent leaves alone: inside it that axis pushes not at all, beyond
        it the PD acts on the excess. Help that catches falls rather than holds a pose, so the
        learner's own balance is what keeps it near upright; axes left out have none.
    """

    def __init__(
        self,
        gains: Mapping[str, TunedAxis],
        standing_height: float,
        target_speed: float,
        ramp_time: float = 0.0,
        lateral_target: float = 0.0,
        strength: ArrayLike = (1.0, 1.0),
        support_only: bool = False,
        deadband: Mapping[str, float] | None = None,
    ) -> None:
        self.gains = dict(gains)
        self.standing_height = float(standing_height)
        self.lateral_target = float(lateral_target)
        self.target_speed = float(target_speed)
        self.ramp_time = float(ramp_time)
        self.support_only = bool(support_only)
        self.strength = strength
        self.deadband = check_deadband(deadband or {}, BALANCE_AXES)
        self._kp = {axis: g.kp for axis, g in self.gains.items()}
        self._kd = {axis: g.kd for axis, g in self.gains.items()}
        self._last: tuple[float, float] | None = None  # (time, speed error) for its rate

    @property
    def strength(self) -> NDArray[np.float64]:
        return self._strength.copy()

    @strength.setter
    def strength(self, value: ArrayLike) -> None:
        value = np.asarray(value, dtype=float).reshape(-1)
        if value.shape != (2,) or not np.all(np.isfinite(value)) or np.any(value < 0):
            raise ValueError(f"strength must be two finite values >= 0, got {value.tolist()}")
        self._strength = value

    def target_velocity(self, time: float) -> float:
        if self.ramp_time <= 0:
            return self.target_speed
        return self.target_speed * min(1.0, time / self.ramp_time)

    def state_dict(self) -> dict[str, list[float] | None]:
        """What the wrench remembers between steps (the strength is the schedule's)."""
        return {"last": None if self._last is None else list(self._last)}

    def load_state_dict(self, state: dict[str, list[float] | None]) -> None:
        last = state["last"]
        self._last = None if last is None else (float(last[0]), float(last[1]))

    def reset(self) -> None:
        """Forget the last speed error (call at the start of an episode)."""
        self._last = None

    def wrench(self, state: BodyState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Force and torque (world frame, at the pelvis origin) for the pelvis state."""
        balance, propulsion = self._strength
        force, torque = np.zeros(3), np.zeros(3)
        if balance > 0:
            kp = self._kp
            if "height" in kp:
                sag = self.standing_height - state.position[2]
                if not self.support_only or sag > 0:
                    force[2] = self._pd("height", sag, state.velocity[2])
                    if self.support_only:
                        force[2] = max(force[2], 0.0)
            if "lateral" in kp:
                force[1] = self._pd(
                    "lateral", self.lateral_target - state.position[1], state.velocity[1]
                )
            tilt = _tilt(state.rotation)
            for index, axis in ((0, "roll"), (1, "pitch")):
                if axis in kp:
                    torque[index] = self._pd(axis, -tilt[index], state.angular_velocity[index])
            force *= balance
            torque *= balance
        if propulsion > 0 and "forward" in self._kp:
            error = self.target_velocity(state.time) - state.velocity[0]
            rate = 0.0
            if self._last is not None and state.time > self._last[0]:
                rate = (error - self._last[1]) / (state.time - self._last[0])
            self._last = (state.time, error)
            force[0] = propulsion * (self._kp["forward"] * error + self._kd["forward"] * rate)
        if propulsion > 0 and "yaw" in self._kp:
            torque[2] = propulsion * self._pd("yaw", -state.heading, state.angular_velocity[2])
        return force, torque

    def _pd(self, axis: str, error: float, rate: float) -> float:
        """The axis's PD on the part of `error` beyond its deadband, damping the state's `rate`;
        nothing inside the band."""
        band = self.deadband.get(axis, 0.0)
        if abs(error) <= band:
            return 0.0
        return self._kp[axis] * (error - math.copysign(band, error)) - self._kd[axis] * rate

    def summary(self) -> dict[str, Any]:
        return {
            "strength": self._strength.tolist(),
            "standing_height": self.standing_height,
            "target_speed": self.target_speed,
            "ramp_time": self.ramp_time,
            "support_only": self.support_only,
            "deadband": dict(self.deadband),
            "axes": {axis: g.summary() for axis, g in self.gains.items()},
        }


def _tilt(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rotation vector (world frame) that takes world z to the body's z axis: the pelvis's
    lean, with no yaw component."""
    up = rotation[:, 2]
    axis = np.array((-up[1], up[0], 0.0))  # z x up: np.cross costs 20 times as much
    sine = np.linalg.norm(axis)
    if sine < 1e-12:
        return np.zeros(3)
    return axis / sine * np.arctan2(sine, up[2])
