"""The hook through which a parent system (or any helper) pushes on a walker's pelvis.

An environment calls `assistance.wrench(state)` with the assisted body's `BodyState` and applies
the returned force and torque, both in the world frame and at the body's origin, through MuJoCo's
`data.xfrc_applied`. Objects need only match the `Assistance` protocol; it lives here, below rl,
so that controllers implement it and environments consume it without a cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Assistance", "BodyState", "ConstantWrench", "Push", "heading"]


def heading(rotation: NDArray[np.float64]) -> float:
    """The angle (rad, in (-pi, pi], about +z) of a body's x axis in the horizontal plane, from
    its rotation matrix (3 x 3, or MuJoCo's row-major 9): 0 facing +x, the direction of walking."""
    flat = rotation.reshape(9)
    return math.atan2(flat[3], flat[0])


@dataclass(frozen=True, slots=True)
class BodyState:
    """Where the assisted body is, all in the world frame: position (m) and linear velocity (m/s)
    of its origin, orientation as a rotation matrix, angular velocity (rad/s), and the
    simulation time (s) since the episode began."""

    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    time: float
    rotation: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))
    angular_velocity: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    @property
    def heading(self) -> float:
        """`heading` of the body's rotation."""
        return heading(self.rotation)


@runtime_checkable
class Assistance(Protocol):
    """Anything that returns a wrench (force xyz in N, torque xyz in N m; world frame) for a
    body state. None, or a wrench of zeros, is no help."""

    def wrench(self, state: BodyState) -> tuple[ArrayLike, ArrayLike]: ...


class ConstantWrench:
    """The same force and torque at every step; `strength` scales both (0 switches it off)."""

    def __init__(
        self,
        force: ArrayLike = (0.0, 0.0, 0.0),
        torque: ArrayLike = (0.0, 0.0, 0.0),
        strength: float = 1.0,
    ) -> None:
        self.force = np.asarray(force, dtype=float).reshape(3)
        self.torque = np.asarray(torque, dtype=float).reshape(3)
        self.strength = float(strength)

    def wrench(self, state: BodyState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self.strength * self.force, self.strength * self.torque


class Push:
    """A horizontal impulse (N s, + forward) at the assisted body, once per episode: the force
    impulse / duration over the control step that starts at or after `time` (s). A disturbance,
    not help, through the same hook; `reset` (at every episode start) arms it again."""

    def __init__(self, impulse: float, time: float, duration: float) -> None:
        if not (np.isfinite(impulse) and np.isfinite(time) and duration > 0):
            raise ValueError("a push needs a finite impulse and time, and duration > 0")
        self.impulse, self.time, self.duration = float(impulse), float(time), float(duration)
        self.done = False

    def reset(self) -> None:
        self.done = False

    def wrench(self, state: BodyState) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        force = np.zeros(3)
        if not self.done and state.time >= self.time - 1e-9:
            force[0] = self.impulse / self.duration
            self.done = True
        return force, np.zeros(3)
