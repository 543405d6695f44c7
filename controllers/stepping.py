"""A stepping controller for the jointed bipeds (infant-planar, infant, mimo): capture-point
foot placement on the linear inverted pendulum, SIMBICON's torso control, and a toddler's double
support.

Balance by stepping. On the linear inverted pendulum of the robot's centre-of-mass height z0
(Pratt et al. 2006), with omega = sqrt(g / z0), the instantaneous capture point xi = c + c' / omega
is where a foot must land for the body to come to rest over it. Each step's swing foot is
carried from where it lifted to a landing point set at every control step (so that a push moves
the step) by SIMBICON's feedback law in the pendulum's terms, per horizontal axis,

    land = c + offset + c_d (c - stance foot) + c_v c' / omega,

which is the capture point at c_d = 0, c_v = 1: `sagittal_offset` behind it keeps the body
walking (a periodic walk of step length s and step time T lands s / (exp(omega T) - 1) behind
it), `lateral_offset` outside it makes the sway turn back. The swing foot follows a smooth
path, lifted by `clearance` at mid-swing, and the leg's joints come from its inverse kinematics
(hip pitch and roll, knee), the sole kept level.

Posture, from SIMBICON (Yin, Loken & van de Panne 2007): the torso (the pelvis, to which it is
fixed) is held upright by the stance hip, which also takes the swing hip's reaction
(tau_stance = tau_torso - tau_swing); the swing hip follows its targets through a PD softer than
its servo, so that the stance hip can take that reaction.

A toddler's walk has both feet down about a third of the cycle (Sutherland et al. 1980): after
every touchdown both feet stay down for `double_support` s while the trailing ankle pushes off
and (in 3D) the trailing hip shifts the body over the new stance foot; then the trailing foot
lifts and swings for `step_time` s, or until it touches down after `min_swing` s.

The controller works on MuJoCo's model and data of the robot, not on an environment: it reads
the joints' axes and the legs' lengths at the standing posture (`LegJoints`, `_Leg`), so one
class serves every robot whose legs have hip, knee and ankle hinges aligned with the world axes
when standing, whatever their sign conventions and names. It returns joint targets (rad) for
position servos, torques commanded through them where it needs torques; the environment's
action interface turns the targets into actions (`rl.envs.legged.LeggedEnv.position_action`).

Angles are world-aligned: a pitch turns about -y (positive swings the distal end forward, +x),
a roll about +x, a yaw about +z. The pelvis is upright at zero pitch and roll.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from toolbox.errors import GuidewalkError

__all__ = [
    "GAINS_FOLDER",
    "LegJoints",
    "StepPhase",
    "SteppingController",
    "SteppingGains",
    "gains_path",
    "load_gains",
    "save_gains",
    "tuned_robots",
]

GAINS_FOLDER = Path(__file__).with_name("stepping_gains")
"""Where each robot's tuned gains are kept as data (`<robot>.json`, with the command that tuned
them), read by `load_gains`."""

_AXES = {"pitch": (1, -1.0), "roll": (0, 1.0), "yaw": (2, 1.0)}
"""World-aligned angle -> (axis index, sign of the reference direction): pitch about -y."""
_SEGMENTS = ("hip", "knee", "ankle", "toe")


@dataclass(frozen=True)
class SteppingGains:
    """The controller's parameters (m, s, rad, N m). The lateral ones (`lateral_*`, `roll_*`,
    `yaw_*`) serve only robots whose legs have roll and yaw joints (3D)."""

    step_time: float = 0.2
    """Time the swing foot takes to its landing point (s)."""
    min_swing: float = 0.1
    """Swing time (s) before a touchdown ends the swing: a foot that only scuffs does not."""
    double_support: float = 0.04
    """Time both feet stay down after a touchdown (s)."""
    clearance: float = 0.03
    """Swing foot's lift at mid-swing (m)."""
    sagittal_offset: float = 0.02
    """How far behind the capture point the swing foot lands (m)."""
    lateral_offset: float = 0.04
    """How far outside the capture point the swing foot lands (m)."""
    c_v: float = 1.0
    """Sagittal feedback on the centre of mass's velocity, in units of v / omega (1: the
    capture point's)."""
    c_d: float = 0.0
    """Sagittal feedback on the centre of mass's distance ahead of the stance foot (SIMBICON's
    c_d; 0: the capture point's)."""
    lateral_c_v: float = 1.0
    """Coronal feedback on the lateral velocity, in units of v / omega."""
    lateral_c_d: float = 0.0
    """Coronal feedback on the centre of mass's lateral distance from the stance foot."""
    stance_knee: float = -0.1
    """Stance knee (rad; negative bends it)."""
    stance_ankle: float = 0.0
    """Stance ankle torque (N m; positive lifts the toes, which tips the shank and the body
    over the flat foot forward; negative presses the toes down and holds the body back)."""
    knee_gain: float = 40.0
    """Stance and trailing knees' stiffness towards their targets (N m/rad): softer than the
    servo, so that a landing leg's bent knee straightens without throwing the body up."""
    knee_damping: float = 1.0
    """Their damping (N m s/rad)."""
    trail_knee: float = -0.2
    """Trailing knee in double support (rad)."""
    push_ankle: float = -1.0
    """Trailing ankle torque in double support (N m; negative presses the toes down: with the
    heel up, a push-off)."""
    swing_foot: float = 0.0
    """Swing sole's world pitch (rad; positive lifts the toes)."""
    torso_pitch: float = 0.0
    """Pelvis (torso) world pitch the stance hip holds (rad; negative leans forward)."""
    torso_gain: float = 60.0
    """Stance hip torque per rad of pelvis pitch error (N m/rad)."""
    torso_damping: float = 4.0
    """Stance hip torque per rad/s of pelvis pitch rate (N m s/rad)."""
    swing_gain: float = 30.0
    """Swing hip's stiffness towards its targets, pitch and roll (N m/rad)."""
    swing_damping: float = 1.0
    """Swing hip's damping (N m s/rad)."""
    lateral_shift: float = 0.0
    """In double support, the trailing hip's roll target beyond where it is, outwards (rad):
    its foot on the ground, it pushes the body over the stance foot before the swing."""
    roll_gain: float = 100.0
    """Stance hip roll torque per rad of pelvis roll (N m/rad)."""
    roll_damping: float = 5.0
    """Stance hip roll torque per rad/s of pelvis roll rate (N m s/rad)."""
    yaw_gain: float = 10.0
    """Stance hip yaw torque per rad of pelvis heading (N m/rad)."""
    yaw_damping: float = 0.5
    """Stance hip yaw torque per rad/s of pelvis yaw rate (N m s/rad)."""

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if not math.isfinite(value):
                raise ValueError(f"stepping gain {item.name} must be finite, got {value}")
        for name in ("step_time", "min_swing"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        for name in ("double_support", "clearance"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")

    def replace(self, **changes: float) -> SteppingGains:
        """These gains with `changes` (unknown names refused)."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"unknown stepping gains: {', '.join(sorted(unknown))}")
        return SteppingGains(**{**asdict(self), **changes})


@dataclass(frozen=True)
class _Joint:
    actuator: int
    qpos: int
    dof: int
    sign: float
    """+1 when the joint turns the world-aligned way (`_AXES`), -1 when opposite."""


@dataclass(frozen=True)
class LegJoints:
    """Per leg (left first), per segment and world-aligned axis, the actuated joint that turns
    there; found from the model's joint axes and anchors at its reference posture (qpos0, the
    standing posture for guidewalk's robots)."""

    legs: tuple[dict[tuple[str, str], _Joint], dict[tuple[str, str], _Joint]]
    other: tuple[int, ...]
    """Actuators of no segment and axis the controller drives (MIMo's foot rotation and toes):
    held at zero."""
    three_d: bool

    @classmethod
    def from_model(cls, model: mujoco.MjModel, root_body: int = 1) -> LegJoints:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        legs: list[dict[tuple[str, str], _Joint]] = [{}, {}]
        other = []
        for actuator in range(model.nu):
            joint = int(model.actuator_trnid[actuator, 0])
            axis = data.xaxis[joint]
            index = int(np.argmax(np.abs(axis)))
            name = next(a for a, (i, _) in _AXES.items() if i == index)
            reference = _AXES[name][1]
            side = 0 if data.xanchor[joint][1] > 0.0 else 1
            depth, body = 0, int(model.jnt_bodyid[joint])
            while int(model.body_parentid[body]) != root_body:
                body, depth = int(model.body_parentid[body]), depth + 1
            segment = _SEGMENTS[min(depth, len(_SEGMENTS) - 1)]
            key = (segment, name)
            if segment == "toe" or key in legs[side] or abs(axis[index]) < 0.9:
                other.append(actuator)
                continue
            legs[side][key] = _Joint(
                actuator,
                int(model.jnt_qposadr[joint]),
                int(model.jnt_dofadr[joint]),
                1.0 if axis[index] * reference > 0 else -1.0,
            )
        for side, leg in enumerate(legs):
            for key in (("hip", "pitch"), ("knee", "pitch"), ("ankle", "pitch")):
                if key not in leg:
                    raise ValueError(f"leg {side} has no {key[0]} {key[1]} joint")
        three_d = all(("hip", "roll") in leg and ("hip", "yaw") in leg for leg in legs)
        return cls((legs[0], legs[1]), tuple(other), three_d)


@dataclass(frozen=True)
class _Leg:
    """A leg's geometry at the standing posture: the hip joint's centre in the pelvis frame,
    thigh and shank lengths (m), the ankle joint above the sole (m) and behind the sole's site
    (m, along x)."""

    hip: NDArray[np.float64]
    thigh: float
    shank: float
    ankle_height: float
    ankle_back: float

    @classmethod
    def measure(cls, model: mujoco.MjModel, joints: dict, site: int) -> _Leg:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        anchor = {s: data.xanchor[model.dof_jntid[joints[s, "pitch"].dof]] for s in _SEGMENTS[:3]}
        rotation = data.xmat[1].reshape(3, 3)
        sole = data.site_xpos[site]
        return cls(
            hip=rotation.T @ (anchor["hip"] - data.xpos[1]),
            thigh=float(np.linalg.norm(anchor["knee"] - anchor["hip"])),
            shank=float(np.linalg.norm(anchor["ankle"] - anchor["knee"])),
            ankle_height=float(anchor["ankle"][2] - sole[2]),
            ankle_back=float(sole[0] - anchor["ankle"][0]),
        )

    def angles(self, reach: NDArray[np.float64]) -> tuple[float, float, float]:
        """Hip pitch, hip roll and knee (world-aligned signs, rad) that put the ankle at `reach`
        from the hip (pelvis frame; the hip pitches, then rolls, as the infants' joints are
        chained), the knee bending backwards; an unreachable point is approached along its
        direction."""
        a, b = self.thigh, self.shank
        length = float(np.clip(np.linalg.norm(reach), 0.3 * (a + b), 0.995 * (a + b)))
        reach = reach * (length / max(float(np.linalg.norm(reach)), 1e-9))
        knee = math.acos((a * a + b * b - length * length) / (2.0 * a * b)) - math.pi
        back, down = b * math.sin(knee), a + b * math.cos(knee)  # the ankle in the thigh's frame
        roll = math.asin(max(-1.0, min(1.0, reach[1] / down)))
        pitch = math.atan2(reach[0], -reach[2]) - math.atan2(back, down * math.cos(roll))
        return pitch, roll, knee


@dataclass
class StepPhase:
    """The stepping controller's clock: which leg stands, whether the other swings, and for how
    long (s). After a touchdown both feet stay down for `double_support` s; then the trailing
    foot swings until it touches down after `min_swing` s, and the legs swap. A walking
    environment can run it on its feet's contacts as an observation
    (`rl.envs.legged.LeggedEnv`'s `observe_step_phase`), so that a policy knows what the
    controller knows of the step without the controller."""

    double_support: float
    min_swing: float
    stance: int = 0
    swinging: bool = False
    time: float = 0.0

    @classmethod
    def of(cls, gains: SteppingGains, stance: int = 0) -> StepPhase:
        """The clock of a controller with `gains`, at a walk's start: both feet down."""
        return cls(gains.double_support, gains.min_swing, stance)

    @property
    def state(self) -> str:
        """ "double" or "swing"."""
        return "swing" if self.swinging else "double"

    def reset(self, stance: int = 0) -> None:
        self.stance, self.swinging, self.time = stance, False, 0.0

    def advance(self, contacts: tuple[bool, bool], dt: float) -> str | None:
        """Advance by a control step of `dt` s given the feet's contacts (left first); returns
        "lift" when the swing begins, "land" at a touchdown that swaps the legs, else None."""
        self.time += dt
        if not self.swinging and self.time >= self.double_support:
            self.swinging, self.time = True, 0.0
            return "lift"
        if self.swinging and self.time >= self.min_swing and contacts[1 - self.stance]:
            self.stance, self.swinging, self.time = 1 - self.stance, False, 0.0
            return "land"
        return None

    def state_dict(self) -> dict[str, Any]:
        return {"stance": self.stance, "state": self.state, "time": self.time}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.stance, self.time = int(state["stance"]), float(state["time"])
        self.swinging = str(state["state"]) == "swing"


class SteppingController:
    """The stepping controller (module docstring) of one robot.

    Parameters
    ----------
    model
        The robot's compiled MuJoCo model with position servos, its reference posture standing
        (qpos0), the pelvis the root body on a free joint or on planar slides with a pitch
        hinge.
    foot_sites
        Names of the sites at the soles, left first.
    gains
        The controller's parameters.
    com_height
        The centre of mass's height standing (m), the pendulum's length (the robot's Pinocchio
        model gives it: `controllers.parent.body_properties`).
    gravity
        g (m/s^2).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        foot_sites: Sequence[str],
        gains: SteppingGains,
        com_height: float,
        gravity: float = 9.81,
    ) -> None:
        if not np.all(model.actuator_biastype == mujoco.mjtBias.mjBIAS_AFFINE):
            raise ValueError(
                "the stepping controller drives position servos (action_mode='position')"
            )
        if not com_height > 0.0:
            raise ValueError(f"com_height must be positive, got {com_height}")
        self.model = model
        self.gains = gains
        self.omega = math.sqrt(gravity / com_height)
        self.joints = LegJoints.from_model(model)
        self._sites = tuple(
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name) for name in foot_sites
        )
        if min(self._sites) < 0:
            raise ValueError(f"the model has no sites {foot_sites}")
        self.legs = tuple(
            _Leg.measure(model, joints, site)
            for joints, site in zip(self.joints.legs, self._sites, strict=True)
        )
        self._free = int(model.jnt_type[0]) == int(mujoco.mjtJoint.mjJNT_FREE)
        self._servo = [
            (float(model.actuator_gainprm[a, 0]), float(-model.actuator_biasprm[a, 2]),
             float(model.actuator_forcerange[a, 1]))
            for a in range(model.nu)
        ]  # fmt: skip
        self.reset()

    def reset(self, stance: int = 0) -> None:
        """Start a walk standing on both feet, `stance` the leg that stays down first."""
        self.phase = StepPhase.of(self.gains, stance)
        self._lift = np.zeros(3)

    @property
    def stance(self) -> int:
        return self.phase.stance

    @property
    def state(self) -> str:
        return self.phase.state

    def state_dict(self) -> dict[str, Any]:
        """The state machine as plain data (a walk's stance, phase, time in it and where the
        swing foot lifted), which `load_state_dict` restores: a walk resumed mid-step goes on
        as it would have."""
        return {**self.phase.state_dict(), "lift": self._lift.tolist()}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.phase.load_state_dict(state)
        self._lift = np.array(state["lift"], dtype=float)

    # One control step ---------------------------------------------------------------------
    def targets(
        self, data: mujoco.MjData, contacts: tuple[bool, bool], dt: float
    ) -> NDArray[np.float64]:
        """Joint targets (rad, one per actuator) for the next control step of `dt` s, from the
        state in `data` (after mj_step1 or mj_forward: positions and velocities) and the feet's
        contacts (left first); advances the state machine."""
        self._data = data
        if self.phase.advance(contacts, dt) == "lift":
            self._lift = self._ankle(data, 1 - self.stance)
        swing = 1 - self.stance
        self._out = np.zeros(self.model.nu)
        attitude = self._pelvis(data)
        if self.state == "double":
            self._trail(swing, attitude)
        else:
            self._swing(swing, attitude)
        self._stand(attitude)
        return self._out

    def _trail(self, leg: int, attitude: tuple[float, ...]) -> None:
        """Double support: the trailing leg pushes off, its hip left where it is (in 3D pushed
        out by `lateral_shift`)."""
        g = self.gains
        joints = self.joints.legs[leg]
        hip = joints["hip", "pitch"]
        self._put(hip, self._angle(hip))
        self._drive(joints["knee", "pitch"], g.trail_knee, g.knee_gain, g.knee_damping)
        self._hold(joints["ankle", "pitch"], g.push_ankle)
        if self.joints.three_d:
            roll = joints["hip", "roll"]
            self._put(roll, self._angle(roll) + _outwards(leg) * g.lateral_shift)
            self._put(joints["hip", "yaw"], -attitude[2])

    def _swing(self, leg: int, attitude: tuple[float, ...]) -> None:
        """The swing foot on its way from where it lifted to the landing point, by inverse
        kinematics; the hip through the soft PD, knee and ankles by target."""
        g = self.gains
        pitch, roll, yaw = attitude[:3]
        data = self._data
        mujoco.mj_subtreeVel(self.model, data)
        com, velocity = data.subtree_com[1], data.subtree_linvel[1]
        shape = self.legs[leg]
        stance = data.site_xpos[self._sites[self.stance]]
        land = np.empty(2)
        land[0] = (
            com[0]
            - g.sagittal_offset
            - shape.ankle_back
            + g.c_d * (com[0] - stance[0])
            + g.c_v * velocity[0] / self.omega
        )
        if self.joints.three_d:
            land[1] = (
                com[1]
                + _outwards(leg) * g.lateral_offset
                + g.lateral_c_d * (com[1] - stance[1])
                + g.lateral_c_v * velocity[1] / self.omega
            )
        else:
            land[1] = self._lift[1]
        u = min(self.phase.time / g.step_time, 1.0)
        blend = u * u * (3.0 - 2.0 * u)
        target = np.empty(3)
        target[:2] = self._lift[:2] + blend * (land - self._lift[:2])
        # the foot lifts at once (the square root's steep start) and comes down at the end
        target[2] = shape.ankle_height + g.clearance * math.sqrt(math.sin(math.pi * u))
        if u >= 1.0:
            target[2] -= 0.01  # reach for the ground until the foot is down
        rotation = data.xmat[1].reshape(3, 3)
        hip_world = data.xpos[1] + rotation @ shape.hip
        hip_pitch, hip_roll, knee = shape.angles(rotation.T @ (target - hip_world))
        joints = self.joints.legs[leg]
        self._drive(joints["hip", "pitch"], hip_pitch, g.swing_gain, g.swing_damping)
        self._put(joints["knee", "pitch"], knee)
        self._put(joints["ankle", "pitch"], g.swing_foot - pitch - hip_pitch - knee)
        if self.joints.three_d:
            self._drive(joints["hip", "roll"], hip_roll, g.swing_gain, g.swing_damping)
            self._put(joints["hip", "yaw"], -yaw)
            ankle = joints.get(("ankle", "roll"))
            if ankle is not None:
                self._put(ankle, -roll - hip_roll)

    def _stand(self, attitude: tuple[float, ...]) -> None:
        """The stance leg: its hip holds the torso against its tilt and the other hip's
        reaction, its knee by target, its ankle by torque."""
        g = self.gains
        pitch, roll, yaw, pitch_rate, roll_rate, yaw_rate = attitude
        joints = self.joints.legs[self.stance]
        other = self.joints.legs[1 - self.stance]
        torque = g.torso_gain * (pitch - g.torso_pitch) + g.torso_damping * pitch_rate
        self._hold(joints["hip", "pitch"], torque - self._torque(other["hip", "pitch"]))
        self._drive(joints["knee", "pitch"], g.stance_knee, g.knee_gain, g.knee_damping)
        self._hold(joints["ankle", "pitch"], g.stance_ankle)
        if self.joints.three_d:
            torque = g.roll_gain * roll + g.roll_damping * roll_rate
            self._hold(joints["hip", "roll"], torque - self._torque(other["hip", "roll"]))
            torque = g.yaw_gain * yaw + g.yaw_damping * yaw_rate
            self._hold(joints["hip", "yaw"], torque - self._torque(other["hip", "yaw"]))

    # The body's state ---------------------------------------------------------------------
    def _pelvis(self, data: mujoco.MjData) -> tuple[float, float, float, float, float, float]:
        """Pelvis pitch, roll, yaw (rad) and their rates (rad/s)."""
        if not self._free:  # planar: slides x, z and the pitch hinge about -y
            return float(data.qpos[2]), 0.0, 0.0, float(data.qvel[2]), 0.0, 0.0
        r = data.xmat[1]
        w = r.reshape(3, 3) @ data.qvel[3:6]  # a free joint's angular velocity is local
        return (
            math.atan2(-r[2], r[8]),
            math.atan2(-r[5], r[8]),
            math.atan2(r[3], r[0]),
            -float(w[1]),
            float(w[0]),
            float(w[2]),
        )

    def _ankle(self, data: mujoco.MjData, leg: int) -> NDArray[np.float64]:
        """World position of a leg's ankle pitch joint."""
        joint = self.joints.legs[leg]["ankle", "pitch"]
        return data.xanchor[self.model.dof_jntid[joint.dof]].copy()

    # Joint targets and servo torques, in world-aligned signs ------------------------------
    def _angle(self, joint: _Joint) -> float:
        return joint.sign * self._data.qpos[joint.qpos]

    def _put(self, joint: _Joint, target: float) -> None:
        self._out[joint.actuator] = joint.sign * target

    def _torque(self, joint: _Joint) -> float:
        """The torque its servo will give for the target already put, clipped at its limit."""
        kp, kv, limit = self._servo[joint.actuator]
        rate = joint.sign * self._data.qvel[joint.dof]
        torque = kp * (joint.sign * self._out[joint.actuator] - self._angle(joint)) - kv * rate
        return min(max(torque, -limit), limit)

    def _drive(self, joint: _Joint, target: float, gain: float, damping: float) -> None:
        """A PD torque towards `target` (clipped at the joint's limit), through its servo."""
        _, _, limit = self._servo[joint.actuator]
        rate = joint.sign * self._data.qvel[joint.dof]
        torque = gain * (target - self._angle(joint)) - damping * rate
        self._hold(joint, min(max(torque, -limit), limit))

    def _hold(self, joint: _Joint, torque: float) -> None:
        """Put the target at which the joint's servo gives `torque` now (a torque command
        through a position servo)."""
        kp, kv, _ = self._servo[joint.actuator]
        rate = joint.sign * self._data.qvel[joint.dof]
        self._put(joint, self._angle(joint) + (torque + kv * rate) / kp)


def _outwards(leg: int) -> float:
    """+1 for the left leg, whose outwards is +y (a +x roll of the leg), -1 for the right."""
    return 1.0 if leg == 0 else -1.0


def gains_path(robot: str, folder: Path = GAINS_FOLDER) -> Path:
    """The file of `robot`'s tuned gains, `<folder>/<robot>.json` (which may not exist)."""
    return folder / f"{robot}.json"


def tuned_robots(folder: Path = GAINS_FOLDER) -> list[str]:
    """The robots with tuned gains in `folder`, sorted."""
    return sorted(path.stem for path in folder.glob("*.json"))


def load_gains(robot: str, folder: Path = GAINS_FOLDER) -> SteppingGains:
    """The tuned gains of `robot` (`gains_path`); GuidewalkError if it has none."""
    path = gains_path(robot, folder)
    if not path.is_file():
        raise GuidewalkError(
            f"no stepping gains for {robot!r} in {folder}; tuned robots: "
            f"{', '.join(tuned_robots(folder))}"
        )
    return SteppingGains(**json.loads(path.read_text())["gains"])


def save_gains(
    robot: str, gains: SteppingGains, record: Mapping[str, Any], folder: Path = GAINS_FOLDER
) -> Path:
    """Write `gains` with `record` (how they were tuned: command, commit, score) as
    `<folder>/<robot>.json`; returns the path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = gains_path(robot, folder)
    path.write_text(json.dumps({"robot": robot, "gains": asdict(gains), **record}, indent=2) + "\n")
    return path
