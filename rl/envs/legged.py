"""Walking environments of the jointed bipeds: `guidewalk/InfantPlanar-v0`, `guidewalk/Infant-v0`,
`guidewalk/Bolt-v0` and `guidewalk/MIMo-v0`, all one class over the robot registry."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from controllers.assistance import Assistance
from controllers.stepping import StepPhase, load_gains
from rl.envs.gait_phase import add_gait_sensors
from rl.envs.mirror import Mirror, joint_mirror
from rl.envs.walker import WalkerEnv
from rl.profiles import Legs, profile
from robots.description import RobotDescription
from robots.mjcf import mujoco_state
from robots.registry import get_robot

__all__ = ["ACTION_MODES", "BoltEnv", "InfantEnv", "InfantPlanarEnv", "LeggedEnv", "MIMoEnv"]


ACTION_MODES = ("torque", "position")
"""How an action drives the joints: "torque", a normalised torque per joint; "position", a
joint target about the standing posture held by a PD servo (`legged_mjcf`)."""


def legged_mjcf(
    description: RobotDescription,
    legs: Legs,
    timestep: float,
    action_mode: str = "torque",
    saturation_angle: float = 0.3,
) -> tuple[str, tuple]:
    """The robot's MJCF (from its description) with the gait sensors added, every geom named
    (unnamed ones get "<body>_geom<i>"), and the foot geoms' names per leg.

    With `action_mode="position"` every torque motor becomes a MuJoCo position servo on its
    joint: stiffness kp = torque limit / `saturation_angle` (the servo saturates at that
    tracking error), critically damped for the joint's reflected inertia (MuJoCo's
    `dampratio`, which the compiler turns into kv from the inertia at the model's reference
    configuration; damping is integrated implicitly by implicitfast), force limited to the
    joint's torque limit, control in joint angles (rad) over the joint's range."""
    if action_mode not in ACTION_MODES:
        raise ValueError(
            f"action_mode must be one of {', '.join(ACTION_MODES)}, got {action_mode!r}"
        )
    if not (math.isfinite(saturation_angle) and saturation_angle > 0.0):
        raise ValueError(f"saturation_angle must be positive, got {saturation_angle}")
    root = ET.fromstring(description.mjcf(timestep=timestep, integrator="implicitfast"))
    if action_mode == "position":
        _position_servos(root, description, saturation_angle)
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


def _position_servos(root: ET.Element, description: RobotDescription, saturation: float) -> None:
    joints = {j.name: j for j in description.joints}
    actuator = root.find("actuator")
    for index, motor in enumerate(list(actuator)):
        joint = joints[motor.get("joint")]
        low, high = joint.range if joint.range is not None else (-math.pi, math.pi)
        limit = float(joint.torque_limit)
        servo = ET.Element(
            "position",
            name=motor.get("name"),
            joint=joint.name,
            kp=repr(limit / saturation),
            dampratio="1",
            ctrlrange=f"{low!r} {high!r}",
            forcerange=f"{-limit!r} {limit!r}",
        )
        actuator.remove(motor)
        actuator.insert(index, servo)


_Servo = tuple[float, float, float, float, int, int, float, float, float]
"""One position servo: standing angle, half range, range bounds, qpos and qvel address, kp, kv
and torque limit."""

_STANCE_FLAGS = ((1.0, 0.0), (0.0, 1.0))


class LeggedEnv(WalkerEnv):
    r"""
    ## Description
    A jointed biped of guidewalk's robot registry (`robots.registry`) on flat ground, built in
    MuJoCo from the robot's one description, with a torque motor on every actuated joint. The
    goal is to walk forward (+x). Subclasses fix the robot: `InfantPlanarEnv` (an
    18-month-old's legs with MIMo's numbers, in the sagittal plane), `InfantEnv` (the same in
    3D), `BoltEnv` (ODRI Bolt) and `MIMoEnv` (MIMo v1's legs, from $MIMO_ASSETS).

    ## Action Space
    `Box(-1, 1, (nu,), float32)`, one value per actuated joint in the description's joint order
    (left leg first for the infants), by `action_mode`:
    - `"torque"` (default): the joint's torque as a fraction of its limit (N m);
    - `"position"`: the joint's target angle, q_stand + a * half the joint's range, clipped to
      the range, held by a PD servo whose torque saturates at the joint's limit
      (`legged_mjcf`: kp = limit / `saturation_angle`, critically damped). Servos make smooth,
      unsaturated torques out of a policy's bang-bang outputs, as in most legged-robot RL.

    ## Observation Space
    `Box(-inf, inf, (n,), float32)`, in order: qpos without the base's horizontal position
    (x for a planar base, x and y for a free one; a free base's orientation is MuJoCo's
    quaternion w x y z), qvel (a free base: world linear, body angular velocity), the gait
    phase (theta1, theta2, dtheta1, dtheta2) of `rl.envs.gait_phase` (stance leg first), the
    two feet's contact flags (1.0 when the ground pushes on the foot, left first), and which
    leg the gait phase counts as stance (1.0 for it, 0.0 for the other, left first). The last
    is what tells a policy, standing on both feet, which leg steps next: without it a
    symmetric stance is its own mirror image, and a mirror-symmetric policy could only answer
    it with a symmetric action, that is, never take the first step. With `observe_last_step`,
    last, the last touchdown's jump (`RewardTerms.last_jump`, m): the `step` and `symmetry`
    terms pay a touchdown against the step before it, which the rest of the observation does
    not show once that foot has lifted again. With `observe_step_phase`, last, the stepping
    controller's clock run on the feet's contacts (`controllers.stepping.StepPhase`, with the
    robot's tuned timing): 1.0 while a foot swings (0.0 with both down), the time in that
    phase over the gains' `step_time` (capped at 2), and its stance leg (+1 left, -1 right).
    A policy that observes it knows where in the step the controller would be, which a
    memoryless actor cannot tell from the state (docs/experiments/infant_3d.md, "Cloning the
    controller"); it decides no action.

    ## Rewards
    As the compass's (`rl.envs.reward_terms`): chosen by `rewards={name: weight}` among `or`,
    `for`, `alive`, `fall`, `jerk`, `energy`, `distance`, `progress`, `speed`, `step`,
    `symmetry`, `swing`, `single`, `flight`, `width` and `heading`; default Harnack et al.'s
    weights; `reward_targets` sets the targets of `speed`, `step`, `swing` and `width`
    (`target_speed`, `target_step`, `target_swing`, `target_width`). `or` reads the gait
    phase's (theta1, theta2, dtheta1, dtheta2), `for` the base's x, `energy` the sum of
    absolute normalised torques, `distance` the stance foot's travel at the last step,
    `progress` its travel in each step, `speed` the base's forward speed against a target,
    `step` each step's length against a target, `symmetry` its difference from the step before
    it, `swing` how long the landing foot was off the ground against a target, `single` the
    steps with one foot on the ground, `flight` those with neither, `width` the feet's lateral
    distance beyond a target, `heading` the pelvis's turn from +x.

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
    `touchdown`, `swing_time` (at a touchdown, the seconds its foot swung, off the ground
    while the other foot was on it, else 0), `single_support` (exactly one foot on the
    ground), `flight` (neither foot on it), `foot_width` (the feet's lateral distance, m),
    `heading` (the pelvis's, rad, 0 facing +x), `x_position` (base), `unstable`, `reward_*`.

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
        action_mode: str = "torque",
        saturation_angle: float = 0.3,
        reward_targets: Mapping[str, float] | None = None,
        observe_last_step: bool = False,
        observe_step_phase: bool = False,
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
        xml, self.foot_geoms = legged_mjcf(
            self.description,
            profile(self.robot).legs,
            physics_timestep,
            action_mode,
            saturation_angle,
        )
        self.action_mode = action_mode
        self.assisted_body = entry.pelvis
        root = self.description.bodies[0].joints
        self._free = any(j.kind == "free" for j in root)
        q = entry.standing_configuration(self.description)
        self._stand_qpos, _ = mujoco_state(self.description, q, np.zeros(len(q) - self._free))
        self._n_skip = n_skip = 2 if self._free else 1
        self._root_nq = 7 if self._free else len(root)
        self._root_nv = 6 if self._free else len(root)
        model = mujoco.MjModel.from_xml_string(xml)
        self.observe_last_step = bool(observe_last_step)
        self.step_phase, self._phase_scale = None, 1.0
        """The stepping controller's clock the observation shows, if it does."""
        if observe_step_phase:
            gains = load_gains(self.robot)
            self.step_phase, self._phase_scale = StepPhase.of(gains), 1.0 / gains.step_time
        observation_size = (
            model.nq - n_skip + model.nv + 8 + self.observe_last_step + 3 * bool(observe_step_phase)
        )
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
            reward_targets=reward_targets,
        )
        height_index = 2 if self._free else 1
        self._stand_height = float(self._stand_qpos[height_index])
        self.fall_height = float(fall_height) * self._stand_height
        self._cos_tilt = math.cos(self.max_tilt)
        self._servo = self._servo_map() if action_mode == "position" else None

    def _bind_views(self) -> None:
        super()._bind_views()
        data, pelvis = self.data, self._assisted
        self._observed_qpos = data.qpos[self._n_skip :]
        self._qvel = data.qvel
        self._pelvis_height = data.xpos[pelvis, 2:]
        self._pelvis_up = data.xmat[pelvis, 8:]  # z of the pelvis's z axis

    # Physics -------------------------------------------------------------------------------
    def _servo_map(self) -> tuple[_Servo, ...]:
        """Each actuator's servo (for its torque at the step's start too, the effort), in
        Python numbers: on a dozen actuators a loop over them is about 4 times faster than
        numpy's per-call cost (`guidewalk bench env`)."""
        model = self.model
        joints = model.actuator_trnid[:, 0]
        low, high = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
        columns = (
            self._stand_qpos[model.jnt_qposadr[joints]],
            (high - low) / 2.0,
            low,
            high,
            model.jnt_qposadr[joints],
            model.jnt_dofadr[joints],
            model.actuator_gainprm[:, 0],
            -model.actuator_biasprm[:, 2],
            model.actuator_forcerange[:, 1],
        )
        return tuple(zip(*(column.tolist() for column in columns), strict=True))

    def _apply_action(self, action: list[float]) -> float:
        if self._servo is None:
            self._ctrl[:] = action
            return sum(map(abs, action))
        qpos, qvel = self._qpos.tolist(), self._qvel.tolist()
        targets, effort = [], 0.0
        servos = zip(self._servo, action, strict=True)
        for (stand, half, low, high, qadr, vadr, kp, kv, limit), u in servos:
            target = stand + half * u
            target = low if target < low else high if target > high else target
            targets.append(target)
            share = abs(kp * (target - qpos[qadr]) - kv * qvel[vadr]) / limit
            effort += 1.0 if share > 1.0 else share
        self._ctrl[:] = targets
        return effort

    def position_action(self, targets: Sequence[float]) -> NDArray[np.float32]:
        """The action that sets the position servos' targets to `targets` (rad, one per
        actuator), clipped to the action's range: how a model-based controller
        (`controllers.stepping`) drives this environment through a policy's interface."""
        if self._servo is None:
            raise ValueError("position_action needs action_mode='position'")
        if len(targets) != len(self._servo):
            raise ValueError(f"expected {len(self._servo)} targets, got {len(targets)}")
        action = [(t - servo[0]) / servo[1] for servo, t in zip(self._servo, targets, strict=True)]
        return np.clip(np.array(action, dtype=np.float32), -1.0, 1.0)

    def _fallen(self) -> bool:
        return bool(
            self._pelvis_height[0] < self.fall_height or self._pelvis_up[0] < self._cos_tilt
        )

    def _hip_x(self) -> float:
        return float(self._qpos[0])

    def mirror(self) -> Mirror:
        """The left-right mirror of this environment's observation and action
        (`rl.envs.mirror`): joints onto their partners, the gait phase (stance first) onto
        itself, the feet's contact and stance flags swapped, the last step's jump kept."""
        model = self.model
        qpos_perm, qpos_sign, qvel_perm, qvel_sign = joint_mirror(model)
        skip = self._n_skip
        nq, nv = model.nq - skip, model.nv
        # the phase (stance first) stays; the contacts and the stance flags swap
        gait = nq + nv + np.array([0, 1, 2, 3, 5, 4, 7, 6])
        last_step = nq + nv + 8 + np.arange(self.observe_last_step)  # a length: its own mirror
        # the step phase: swinging and time are their own mirror, the stance sign flips
        phase = nq + nv + 8 + len(last_step) + np.arange(3 if self.step_phase else 0)
        obs_perm = np.concatenate((qpos_perm[skip:] - skip, nq + qvel_perm, gait, last_step, phase))
        phase_sign = [1.0, 1.0, -1.0][: len(phase)]
        obs_sign = np.concatenate(
            (qpos_sign[skip:], qvel_sign, np.ones(8 + len(last_step)), phase_sign)
        )
        dofs = model.jnt_dofadr[model.actuator_trnid[:, 0]]  # every actuator drives one joint
        actuator_of_dof = {int(d): a for a, d in enumerate(dofs)}
        act_perm = np.array([actuator_of_dof[int(qvel_perm[d])] for d in dofs])
        act_sign = qvel_sign[dofs]
        return Mirror(obs_perm, obs_sign.astype(np.float32), act_perm, act_sign.astype(np.float32))

    def _observation(self) -> NDArray[np.float32]:
        gait = self.gait
        flags = _STANCE_FLAGS[gait.stance]
        if self.observe_last_step:
            flags += (self._rewards.last_jump,)
        phase = self.step_phase
        if phase is not None:
            flags += (
                float(phase.swinging),
                min(phase.time * self._phase_scale, 2.0),
                1.0 - 2.0 * phase.stance,
            )
        return np.concatenate(
            (self._observed_qpos, self._qvel, gait.state + gait.contacts, flags),
            dtype=np.float32,
        )

    def _gait_updated(self) -> None:
        if self.step_phase is not None:
            self.step_phase.advance(self.gait.contacts, self.dt)

    def episode_state(self) -> dict[str, Any]:
        state = super().episode_state()
        if self.step_phase is not None:
            state["step_phase"] = self.step_phase.state_dict()
        return state

    def restore_episode_state(self, state: dict[str, Any]) -> None:
        super().restore_episode_state(state)
        if self.step_phase is not None:
            self.step_phase.load_state_dict(state["step_phase"])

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
        if self.step_phase is not None:
            self.step_phase.reset(stance=0)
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
