"""Walking environments of the jointed bipeds: `guidewalk/InfantPlanar-v0`, `guidewalk/Infant-v0`,
`guidewalk/Bolt-v0` and `guidewalk/MIMo-v0`, all one class over the robot registry."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from controllers.assistance import Assistance
from rl.gait_phase import add_gait_sensors
from rl.walker_env import WalkerEnv
from robots.description import RobotDescription
from robots.mjcf import mujoco_state
from robots.registry import get_robot

__all__ = ["LEGS", "BoltEnv", "InfantEnv", "InfantPlanarEnv", "LeggedEnv", "Legs", "MIMoEnv"]


@dataclass(frozen=True)
class Legs:
    """Where a robot's legs are, for the gait phase: per leg (left first, as the registry's
    foot sites), the body whose origin is the hip point, and the bodies whose geoms are the
    foot (or, as "geom:NAME", single geoms)."""

    hip_bodies: tuple[str, str]
    feet: tuple[tuple[str, ...], tuple[str, ...]]


LEGS: dict[str, Legs] = {
    "infant-planar": Legs(("left_thigh", "right_thigh"), (("left_foot",), ("right_foot",))),
    "infant": Legs(("left_thigh", "right_thigh"), (("left_foot",), ("right_foot",))),
    "bolt": Legs(("FL_UPPER_LEG", "FR_UPPER_LEG"), (("geom:left_foot",), ("geom:right_foot",))),
    "mimo": Legs(
        ("left_upper_leg", "right_upper_leg"),
        (("left_foot", "left_toes"), ("right_foot", "right_toes")),
    ),
}


def legged_mjcf(description: RobotDescription, legs: Legs, timestep: float) -> tuple[str, tuple]:
    """The robot's MJCF (from its description) with the gait sensors added, every geom named
    (unnamed ones get "<body>_geom<i>"), and the foot geoms' names per leg."""
    root = ET.fromstring(description.mjcf(timestep=timestep, integrator="implicitfast"))
    bodies = {b.get("name"): b for b in root.iter("body")}
    for name, body in bodies.items():
        for i, geom in enumerate(body.findall("geom")):
            if geom.get("name") is None:
                geom.set("name", f"{name}_geom{i}")
    feet = []
    for spec in legs.feet:
        names: list[str] = []
        for item in spec:
            if item.startswith("geom:"):
                names.append(item.removeprefix("geom:"))
            else:
                names += [
                    g.get("name") for g in bodies[item].findall("geom") if g.get("contype") != "0"
                ]
        feet.append(tuple(names))
    foot_sites = get_robot(description.name).foot_sites
    add_gait_sensors(root, legs.hip_bodies, foot_sites, feet)
    return ET.tostring(root, encoding="unicode"), tuple(feet)


class LeggedEnv(WalkerEnv):
    r"""
    ## Description
    A jointed biped of guidewalk's robot registry (`robots.registry`) on flat ground, built in
    MuJoCo from the robot's one description, with a torque motor on every actuated joint. The
    goal is to walk forward (+x). Subclasses fix the robot: `InfantPlanarEnv` (an
    18-month-old's legs with MIMo's numbers, in the sagittal plane), `InfantEnv` (the same in
    3D), `BoltEnv` (ODRI Bolt) and `MIMoEnv` (MIMo v1's legs, from $MIMO_ASSETS).

    ## Action Space
    `Box(-1, 1, (nu,), float32)`: one normalised torque per actuated joint, in the description's
    joint order (left leg first for the infants), times the joint's torque limit (N m).

    ## Observation Space
    `Box(-inf, inf, (n,), float32)`, in order: qpos without the base's horizontal position
    (x for a planar base, x and y for a free one; a free base's orientation is MuJoCo's
    quaternion w x y z), qvel (a free base: world linear, body angular velocity), the gait
    phase (theta1, theta2, dtheta1, dtheta2) of `rl.gait_phase` (stance leg first), and the two
    feet's contact flags (1.0 when the ground pushes on the foot, left first).

    ## Rewards
    As the compass's (`rl.reward_terms`): chosen by `rewards={name: weight}` among `or`, `for`,
    `alive`, `fall`, `jerk`, `energy`, `distance` and `progress`; default Harnack et al.'s
    weights. `or` reads the gait phase's (theta1, theta2, dtheta1, dtheta2), `for` the base's
    x, `energy` the sum of absolute normalised torques, `distance` the stance foot's travel at
    the last step, `progress` its travel in each step (the trainer's infant-planar presets pay
    the distance so, `rl.trainer.DISTANCE_REWARD`).

    ## Starting State
    The registry's standing configuration (the description's posture, base upright, feet on the
    floor), the left leg in stance, plus uniform noise in [-reset_noise_scale,
    reset_noise_scale] on every joint angle and every velocity (default 0.005).

    ## Episode End
    Terminated when the robot falls: the base's height is below `fall_height` times its standing
    height (default 0.6), or the base's tilt from upright (the angle between its z axis and the
    world's) exceeds `max_tilt` (default 1.0 rad). Truncated after `episode_duration` (default
    10 s) or when the simulation turns unstable (`info["unstable"]`). The last step's `info`
    holds the episode's `distance`, `mean_speed`, `steps_taken`, `cycle_adherence` and
    `episode_time`.

    ## Info
    Every step: `theta1`, `theta2`, `dtheta1`, `dtheta2`, `stance` (0 left, 1 right),
    `touchdown`, `x_position` (base), `unstable`, `reward_*`.

    ## Assistance
    `assistance` (or `set_assistance`) takes an `controllers.assistance.Assistance`, whose wrench is
    applied at the base body's origin (the pelvis), in the world frame, held over each control
    step.

    ## Physics
    MuJoCo's implicitfast integrator at `physics_timestep` (default 0.002 s), so 5 substeps per
    0.01 s control step; joints carry no damping or friction beyond the description's.
    """

    robot = ""

    def __init__(
        self,
        *,
        rewards: Mapping[str, float] | None = None,
        automaton: str = "harnack",
        assistance: Assistance | None = None,
        reset_noise_scale: float = 0.005,
        fall_height: float = 0.6,
        max_tilt: float = 1.0,
        control_step: float = 0.01,
        physics_timestep: float = 0.002,
        episode_duration: float = 10.0,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        description: RobotDescription | None = None,
    ) -> None:
        entry = get_robot(self.robot)
        self.description = description or entry.description()
        if not reset_noise_scale >= 0.0:
            raise ValueError(f"reset_noise_scale must be >= 0, got {reset_noise_scale}")
        if not (0.0 < fall_height < 1.0):
            raise ValueError(
                f"fall_height must lie in (0, 1) (of standing height), got {fall_height}"
            )
        if not (0.0 < max_tilt <= math.pi):
            raise ValueError(f"max_tilt must lie in (0, pi] rad, got {max_tilt}")
        self.reset_noise_scale = float(reset_noise_scale)
        self.max_tilt = float(max_tilt)
        xml, self.foot_geoms = legged_mjcf(self.description, LEGS[self.robot], physics_timestep)
        self.assisted_body = entry.pelvis
        root = self.description.bodies[0].joints
        self._free = any(j.kind == "free" for j in root)
        q = entry.standing_configuration(self.description)
        self._stand_qpos, _ = mujoco_state(self.description, q, np.zeros(len(q) - self._free))
        self._n_skip = n_skip = 2 if self._free else 1
        self._root_nq = 7 if self._free else len(root)
        self._root_nv = 6 if self._free else len(root)
        model = mujoco.MjModel.from_xml_string(xml)
        observation_size = model.nq - n_skip + model.nv + 6
        super().__init__(
            xml,
            name=self.robot,
            n_actions=model.nu,
            observation_size=observation_size,
            physics_timestep=physics_timestep,
            control_step=control_step,
            episode_duration=episode_duration,
            rewards=rewards,
            automaton=automaton,
            assistance=assistance,
            render_mode=render_mode,
            width=width,
            height=height,
            camera={"trackbodyid": 1, "distance": 1.5, "elevation": -10.0, "azimuth": 90.0},
        )
        height_index = 2 if self._free else 1
        self._stand_height = float(self._stand_qpos[height_index])
        self.fall_height = float(fall_height) * self._stand_height
        self._cos_tilt = math.cos(self.max_tilt)

    _VIEWS = (*WalkerEnv._VIEWS, "_observed_qpos", "_qvel", "_pelvis_height", "_pelvis_up")

    def _bind_views(self) -> None:
        super()._bind_views()
        data, pelvis = self.data, self._assisted
        self._observed_qpos = data.qpos[self._n_skip :]
        self._qvel = data.qvel
        self._pelvis_height = data.xpos[pelvis, 2:]
        self._pelvis_up = data.xmat[pelvis, 8:]  # z of the pelvis's z axis

    # Physics -------------------------------------------------------------------------------
    def _apply_action(self, action: list[float]) -> float:
        self._ctrl[:] = action
        return sum(map(abs, action))

    def _fallen(self) -> bool:
        return bool(
            self._pelvis_height[0] < self.fall_height or self._pelvis_up[0] < self._cos_tilt
        )

    def _hip_x(self) -> float:
        return float(self._qpos[0])

    def _observation(self) -> NDArray[np.float32]:
        gait = self.gait
        return np.concatenate(
            (self._observed_qpos, self._qvel, gait.state + gait.contacts), dtype=np.float32
        )

    # Episodes ------------------------------------------------------------------------------
    def reset_model(self) -> NDArray[np.float32]:
        noise = self.reset_noise_scale
        qpos = self._stand_qpos.copy()
        qvel = np.zeros(self.model.nv)
        if noise:
            joints = self.model.nq - self._root_nq
            draw = self.np_random.uniform(-noise, noise, joints + self.model.nv)
            qpos[self._root_nq :] += draw[:joints]
            qvel += draw[joints:]
        self.set_state(qpos, qvel)
        return self._begin_episode(stance=0)


class InfantPlanarEnv(LeggedEnv):
    __doc__ = LeggedEnv.__doc__
    robot = "infant-planar"


class InfantEnv(LeggedEnv):
    __doc__ = LeggedEnv.__doc__
    robot = "infant"


class BoltEnv(LeggedEnv):
    __doc__ = LeggedEnv.__doc__
    robot = "bolt"


class MIMoEnv(LeggedEnv):
    __doc__ = LeggedEnv.__doc__
    robot = "mimo"
