"""`guidewalk/Compass-v0`: the compass walker in MuJoCo, actuated as Harnack et al.'s."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

from controllers.assistance import Assistance
from rl.envs.gait_phase import add_gait_sensors
from rl.envs.walker import WalkerEnv
from robots.compass import (
    HARNACK_START,
    HARNACK_TORQUE_RANGE,
    CompassParams,
    compass_description,
    compass_params,
)
from toolbox.compass import HARNACK_PASSIVE_PERIOD, HARNACK_PASSIVE_STEP

__all__ = ["HARNACK_START", "PASSIVE_GAIT_TARGETS", "CompassEnv", "compass_mjcf"]

PASSIVE_GAIT_TARGETS = {
    "target_speed": HARNACK_PASSIVE_STEP / HARNACK_PASSIVE_PERIOD,
    "target_step": HARNACK_PASSIVE_STEP,
}
"""The `speed` and `step` terms' targets: the passive limit cycle's speed (m/s) and step (m) on
Harnack's walker (`toolbox.compass`)."""

FOOT_FRICTION = 2.0
"""Sliding friction of the feet when they are held by contact (`pin_stance_foot=False`): high
enough that a stance foot does not slip in a compass gait."""


def compass_mjcf(
    params: CompassParams,
    slope: float = 0.0,
    timestep: float = 0.001,
    friction: float = FOOT_FRICTION,
) -> str:
    """The compass walker's MJCF (from its one description) with what the environment adds:
    an elliptic friction cone, high-friction condim-3 feet, a motor of gear 1 on each leg's
    hinge (torques in N m, no control range: the environment bounds them), an inactive connect
    equality per foot ("pin_a", "pin_b": the foot's centre to a world point set when it is
    switched on) and the gait sensors."""
    root = ET.fromstring(
        compass_description(params).mjcf(slope=slope, timestep=timestep, actuators=False)
    )
    root.find("option").set("cone", "elliptic")
    for geom in root.iter("geom"):
        if geom.get("name", "").startswith("foot_"):
            geom.set("condim", "3")
            geom.set("friction", f"{friction!r} 0.005 0.0001")
            geom.set("solref", f"{2 * timestep!r} 1")  # as stiff as the time step allows
    actuator = ET.SubElement(root, "actuator")
    equality = ET.SubElement(root, "equality")
    anchor = f"0 0 {-params.leg_length!r}"
    for leg in "ab":
        ET.SubElement(actuator, "motor", name=f"hip_{leg}", joint=f"hip_{leg}", gear="1")
        ET.SubElement(
            equality,
            "connect",
            name=f"pin_{leg}",
            body1=f"leg_{leg}",
            anchor=anchor,
            active="false",
            solref=f"{2 * timestep!r} 1",
        )
    add_gait_sensors(root, ("hip", "hip"), ("foot_a", "foot_b"), (("foot_a",), ("foot_b",)))
    return ET.tostring(root, encoding="unicode")


class CompassEnv(WalkerEnv):
    r"""
    ## Description
    The planar compass walker of Goswami et al. and Harnack et al.: two straight legs of length
    a + b with point masses, joined at a point-mass hip, on flat ground (or a slope descending
    towards +x). It is built in MuJoCo from `robots.compass`, the same description as the
    toolbox's analytic `CompassWalker`, and actuated as Harnack et al.'s walker: an ankle torque
    u1 on the stance leg against the ground and a hip torque u2 between the legs, so that the
    generalised forces on (theta1, theta2) are S u with S = [[1, 1], [0, -1]]. The goal is to
    walk forward (+x).

    ## Contact and heel strike
    MuJoCo cannot ignore mid-stance scuffing by itself (the swing foot of a straight-legged
    walker passes through the ground beside the stance foot), so the environment applies the
    analytic guard itself: the swing foot is *armed* only once it is ahead of the stance foot
    and clear of the ground, and stays armed while it is ahead; only an armed foot can touch
    down. The feet are the description's spheres (radius r = 0.02 m), and the ground acts on
    their centres, r above it, so the walker is the analytic point-footed one on ground raised by
    r. Two models of the feet, by `pin_stance_foot`:

    - `True` (default), the analytic model: the stance foot's centre is held by a `connect`
      equality constraint (a pin) at its touch-down point, and the feet have no contacts at all.
      It can neither slip nor lift off, so the ankle torque always has ground to push against,
      as in Harnack et al.'s model. A control step in which the armed swing foot may land is
      stepped one physics substep at a time; after the substep in which its centre comes within
      r of the ground, the pins swap (the old stance foot is released, the new one pinned where
      it touched), so that the pin's constraint makes the plastic heel strike with the trailing
      foot free, as the toolbox's impact map does. Passively on the goswami slope of 0.0525 rad
      this walks the analytic limit cycle with the step period to 0.01 % and the step length to
      0.1 % (`rl.envs.compass_check.passive_mujoco_walk`); under constant torques the first step
      follows the analytic one to about 0.01 rad/s, and Asano's virtual-gravity controller
      (`controllers.virtual_gravity`) walks 7.65 m in 13 steps in 10 s, as in the analytic
      model.
    - `False`, unilateral contact: the stance foot's contact is on, the swing foot's only while
      armed (switched before each control step). The stance foot is held by friction (condim 3,
      friction 2, elliptic cone: it does not slip) and rolls on its sphere; it can lift off
      when the ground would have to pull it down. Heel strike is MuJoCo's contact (plastic:
      MuJoCo's contacts do not bounce), found at the end of the control step; the old stance
      foot loses its contact at the next. Passively this reproduces the analytic period to
      0.15 %.

    Either way the legs swap at the touch-down: theta1 becomes the new stance leg.

    ## Action Space
    `Box(-1, 1, (2,), float32)`, mapped linearly onto `torque_range` (default [-2, 0] N m, Harnack
    et al.'s), so -1 is the lower bound and +1 the upper.

    | Num | Action                                  | Min | Max | Unit |
    |-----|-----------------------------------------|-----|-----|------|
    | 0   | u1: ankle torque on the stance leg      | -1  | 1   | N m  |
    | 1   | u2: hip torque between the legs         | -1  | 1   | N m  |

    ## Observation Space
    `Box(-inf, inf, (4,), float32)`: the walker's state in stance/swing roles after the leg swap,
    (theta1, theta2, dtheta1, dtheta2), angles (rad) from the world vertical of each leg's
    hip-to-foot vector, positive with the foot ahead of the hip, and their rates (rad/s). The
    hip's x position is not observed (it is `info["x_position"]`).

    ## Rewards
    Chosen by `rewards={name: weight}` among `or`, `for`, `alive`, `fall`, `jerk`, `energy`,
    `distance`, `progress`, `speed`, `step` and `symmetry` (see `rl.envs.reward_terms`; penalties
    are negative terms, so weights are positive). `reward_targets` sets the targets of `speed` and
    `step` (`target_speed`, `target_step`), by default the passive gait's on Harnack's walker
    (`PASSIVE_GAIT_TARGETS`: 0.5895 m steps every 0.7485 s, `guidewalk analyze compass --params
    harnack --slope 0.07`).
    The default is Harnack et al.'s: 0.01 r_or - 0.001 |a_t - a_(t-1)|^2 - 10 [fall]
    + 1 [final stance-foot distance, at the last step]. `info["reward_<name>"]` holds each
    term's weighted contribution at every step.

    ## Starting State
    Leg a stands with its foot on the ground at x = 0, in `start_state` (default Harnack's
    (0, 0, -0.4, 2.0)), each component plus uniform noise in [-reset_noise_scale,
    reset_noise_scale] (default 0).

    ## Episode End
    Terminated when the walker falls: the hip's height above the ground (along its normal) is at
    or below `fall_height` (default 0.5 m; Harnack et al. end at 0: below 0.5 m the legs are 60
    degrees apart and no step recovers). Truncated after `episode_duration` (default 10 s) or
    when the simulation turns unstable (`info["unstable"]`). The last step's `info` holds the
    episode's `distance` (stance foot travel, m), `mean_speed`, `steps_taken` (heel strikes),
    `cycle_adherence` (the share of control steps that followed the automaton) and
    `episode_time`.

    ## Info
    Every step: `theta1`, `theta2`, `dtheta1`, `dtheta2`, `stance` (0 for leg a, 1 for leg b),
    `touchdown` (the legs swapped in this step), `x_position` (hip), `unstable`, `reward_*`.

    ## Assistance
    `assistance` (or `set_assistance`) takes an `controllers.assistance.Assistance`, whose wrench is
    applied at the hip, in the world frame, held over each control step.

    ## Arguments
    `gymnasium.make("guidewalk/Compass-v0", params="harnack", slope=0.0, ...)`; see `__init__`.
    """

    assisted_body = "hip"

    def __init__(
        self,
        params: CompassParams | str = "harnack",
        slope: float = 0.0,
        *,
        rewards: Mapping[str, float] | None = None,
        automaton: str = "harnack",
        assistance: Assistance | None = None,
        torque_range: tuple[float, float] = HARNACK_TORQUE_RANGE,
        start_state: Sequence[float] = HARNACK_START,
        reset_noise_scale: float = 0.0,
        fall_height: float = 0.5,
        control_step: float = 0.01,
        physics_timestep: float = 0.001,
        episode_duration: float = 10.0,
        friction: float = FOOT_FRICTION,
        pin_stance_foot: bool = True,
        reward_targets: Mapping[str, float] | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        self.params = compass_params(params) if isinstance(params, str) else params
        if not (math.isfinite(slope) and 0.0 <= slope < math.pi / 2):
            raise ValueError(f"slope must lie in [0, pi/2) rad, got {slope}")
        low, high = (float(v) for v in torque_range)
        if not (math.isfinite(low) and math.isfinite(high) and low <= high):
            raise ValueError(f"torque_range must be finite with low <= high, got {torque_range}")
        start = np.asarray(start_state, dtype=float)
        if start.shape != (4,) or not np.isfinite(start).all():
            raise ValueError(f"start_state must be 4 finite numbers, got {start_state}")
        if not reset_noise_scale >= 0.0:
            raise ValueError(f"reset_noise_scale must be >= 0, got {reset_noise_scale}")
        self.slope = float(slope)
        self.pin_stance_foot = bool(pin_stance_foot)
        self.feet_touch = not self.pin_stance_foot
        self.start_state = start
        self.reset_noise_scale = float(reset_noise_scale)
        self.fall_height = float(fall_height)
        self._torque_offset = (low + high) / 2.0
        self._torque_scale = (high - low) / 2.0
        self._torque_limit = max(abs(low), abs(high))
        self._normal = (math.sin(self.slope), 0.0, math.cos(self.slope))
        super().__init__(
            compass_mjcf(self.params, self.slope, physics_timestep, friction),
            name="compass",
            n_actions=2,
            observation_size=4,
            physics_timestep=physics_timestep,
            control_step=control_step,
            episode_duration=episode_duration,
            rewards=rewards,
            automaton=automaton,
            assistance=assistance,
            render_mode=render_mode,
            width=width,
            height=height,
            camera={
                "trackbodyid": 1,
                "distance": 4.0,
                "elevation": -5.0,
                "azimuth": 90.0,
                "lookat": np.array([0.0, 0.0, 0.5]),
            },
            reward_targets={**PASSIVE_GAIT_TARGETS, **(reward_targets or {})},
        )
        self._foot_geoms = tuple(
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, f"foot_{leg}") for leg in "ab"
        )
        self._foot_radius = float(self.model.geom_size[self._foot_geoms[0], 0])
        self._pins = tuple(
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_EQUALITY, f"pin_{leg}")
            for leg in "ab"
        )
        self._sites = tuple(
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, f"foot_{leg}") for leg in "ab"
        )
        self._landing = self._struck = self._armed = False
        self._lookahead = 2.0 * self.dt
        """Time (s) over which a swing foot approaching the ground may land: two control
        steps."""

    _EPISODE_FIELDS = (*WalkerEnv._EPISODE_FIELDS, "_armed", "_struck", "_landing")

    def _bind_views(self) -> None:
        super()._bind_views()
        self._site_xpos = self.data.site_xpos

    # Physics -------------------------------------------------------------------------------
    def _apply_action(self, action: list[float]) -> float:
        u1 = self._torque_offset + self._torque_scale * action[0]
        u2 = self._torque_offset + self._torque_scale * action[1]
        ctrl = self._ctrl
        stance = self.gait.stance
        ctrl[stance] = u1 + u2
        ctrl[1 - stance] = -u2
        return (abs(u1) + abs(u2)) / self._torque_limit if self._torque_limit else 0.0

    def _height(self, point: Sequence[float]) -> float:
        """Height of a world point above the ground, along the ground's normal."""
        nx, _, nz = self._normal
        return nx * point[0] + nz * point[2]

    def _before_physics(self) -> None:
        """The analytic guard (class docstring): the swing foot is armed once it is ahead of the
        stance foot and clear of the ground, and stays armed while it is ahead, so that it is
        armed when it comes down. Without the pin, armed means its contact is on."""
        stance = self.gait.stance
        swing = 1 - stance
        theta1, theta2 = self.gait.state[0], self.gait.state[1]
        if theta2 <= theta1:
            armed = False
        elif self._armed:
            armed = True
        else:
            armed = self._height(self.gait.foot_position(swing)) > self._foot_radius
        self._armed = armed
        if not self.pin_stance_foot:
            contype = self.model.geom_contype
            wanted = 1 if armed else 0
            swing_geom, stance_geom = self._foot_geoms[swing], self._foot_geoms[stance]
            if contype[swing_geom] != wanted or contype[stance_geom] != 1:
                contype[swing_geom] = wanted
                contype[stance_geom] = 1
                mujoco.mj_step1(self.model, self.data)  # collide with the new contact set
            return
        self._landing = False
        if armed:
            s, i = self.gait.values, 12 * swing
            nx, _, nz = self._normal
            clearance = nx * s[i] + nz * s[i + 2] - self._foot_radius
            approach = -(nx * s[i + 3] + nz * s[i + 5])  # speed towards the ground
            self._landing = clearance <= self._lookahead * max(approach, 0.0) + 1e-3

    def _simulate(self) -> None:
        """The control step's physics. With the pin, a step in which the armed swing foot may
        land is taken one substep at a time; after the substep in which the foot's centre comes
        within a foot radius of the ground, the pins swap: the old stance foot is released and
        the new one is held at its centre's point of touch-down, so that the pin's constraint
        makes the plastic heel strike with the trailing foot free, as the analytic impact map
        does."""
        if not self._landing:
            self._advance(self.frame_skip)
            return
        model, data = self.model, self.data
        swing = 1 - self.gait.stance
        site = self._sites[swing]
        nx, _, nz = self._normal
        radius = self._foot_radius
        for done in range(1, self.frame_skip + 1):
            self._advance(1)
            x, _, z = self._site_xpos[site].tolist()
            depth = radius - (nx * x + nz * z)
            if depth >= 0.0:
                data.eq_active[self._pins[1 - swing]] = 0
                model.eq_data[self._pins[swing], 3:6] = (x + depth * nx, 0.0, z + depth * nz)
                data.eq_active[self._pins[swing]] = 1
                mujoco.mj_step1(model, data)  # the constraints of the new pin
                self._struck = True
                self._armed = False
                if done < self.frame_skip:
                    self._advance(self.frame_skip - done)
                return

    def _touchdown(self) -> bool | None:
        if not self.pin_stance_foot:
            return None
        struck, self._struck = self._struck, False
        return struck

    def _fallen(self) -> bool:
        return self._height(self.gait.hip_position(0)) <= self.fall_height

    def _hip_x(self) -> float:
        return float(self._qpos[0])

    def _observation(self) -> NDArray[np.float32]:
        return np.array(self.gait.state, dtype=np.float32)

    # Episodes ------------------------------------------------------------------------------
    def reset_model(self) -> NDArray[np.float32]:
        noise = self.reset_noise_scale
        x = self.start_state
        if noise:
            x = x + self.np_random.uniform(-noise, noise, 4)
        theta1, theta2, dtheta1, dtheta2 = x.tolist()
        length = self.params.leg_length
        nx, _, nz = self._normal
        r = self._foot_radius
        # Leg a stands: its foot sphere rests on the ground at the origin.
        qpos = np.array(
            [
                -length * math.sin(theta1) + r * nx,
                length * math.cos(theta1) + r * nz,
                theta1,
                theta2,
            ]
        )
        qvel = np.array(
            [
                -length * math.cos(theta1) * dtheta1,
                -length * math.sin(theta1) * dtheta1,
                dtheta1,
                dtheta2,
            ]
        )
        pinned = self.pin_stance_foot
        self.model.geom_contype[self._foot_geoms[0]] = 0 if pinned else 1
        self.model.geom_contype[self._foot_geoms[1]] = 0  # with the pin, the feet never collide
        self.model.eq_data[self._pins[0], 3:6] = (r * nx, 0.0, r * nz)
        self.data.eq_active[self._pins[0]] = 1 if pinned else 0
        self.data.eq_active[self._pins[1]] = 0
        self.gait.stance = 0
        self._landing = self._struck = self._armed = False
        self.set_state(qpos, qvel)
        return self._begin_episode(stance=0)
