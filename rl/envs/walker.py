"""What every guidewalk walking environment shares: a MuJoCo model made from a robot description,
normalised actions, the gait phase, reward terms by name, the assistance hook, episode ends and
the episode summary.

Subclasses say how an action becomes torques (`_apply_action`), what they observe
(`_observation`), when the robot has fallen (`_fallen`), where the hip and the stance foot are
(`_hip_x`, `_stance_foot_x`), which body the assistance pushes (`assisted_body`), and how an
episode starts (`reset_model`, ending in `_begin_episode`); they may change what happens just
before the physics (`_before_physics`), the physics itself (`_simulate`) and who decides the
heel strike (`_touchdown`).

A step is: check and clip the action, write the torques, apply the assistance's wrench (held
over the step), run `frame_skip` physics substeps, update the gait phase
(`rl.envs.gait_phase`), then the rewards (`rl.envs.reward_terms`) and the episode's end.

The physics is split at MuJoCo's mj_step1/mj_step2 seam (`_advance`): between control steps
`data` holds mj_step1's results for the current state (kinematics, contacts, constraints,
position and velocity sensors), which the gait phase, the fall test and the assistance read, and
which the next step's first substep integrates from. The substeps are bit for bit those of
`mj_step(nstep=frame_skip)`, and no second kinematics pass is needed. Whoever changes the state
or anything that mj_step1 reads (qpos, qvel, equality activity, contact types) between steps
must run mj_step1 (or mj_forward, as `set_state` does) again.

Bad input and bad physics: an action holding NaN or an infinity raises ValueError; an action
outside [-1, 1] is clipped; a simulation that MuJoCo flags as unstable (its BADQPOS, BADQVEL or
BADQACC warnings; MuJoCo then resets the state itself and prints its warning) ends the episode
as truncated, with `info["unstable"] = True` and zero reward, instead of raising.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

import mujoco
import numpy as np
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.spaces import Box
from numpy.typing import NDArray

from controllers.assistance import Assistance, BodyState, heading
from rl.envs.gait_phase import GaitPhase
from rl.envs.reward_terms import RewardTerms

__all__ = ["WalkerEnv", "model_file"]

_UNSTABLE = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def model_file(xml: str, name: str) -> str:
    """Write `xml` to a cache file named by its hash (gymnasium's MujocoEnv loads models from
    files) and return its path. Written once per distinct model, atomically."""
    digest = hashlib.sha1(xml.encode()).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / "guidewalk-mjcf"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}-{digest}.xml"
    if not path.exists():
        handle, partial = tempfile.mkstemp(dir=folder, suffix=".xml.part")
        with os.fdopen(handle, "w") as stream:
            stream.write(xml)
        os.replace(partial, path)
    return str(path)


def _python(value: Any) -> Any:
    """A numpy scalar as the Python number it holds (checkpoints hold plain data only)."""
    return value.item() if isinstance(value, np.generic) else value


class WalkerEnv(MujocoEnv):
    """Base class of the walking environments (see the module docstring)."""

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"],
    }
    assisted_body: str = ""
    feet_touch: bool = True
    """Whether the feet's touch sensors feel the ground (not the pinned compass's feet)."""

    def __init__(
        self,
        xml: str,
        *,
        name: str,
        n_actions: int,
        observation_size: int,
        physics_timestep: float,
        control_step: float,
        episode_duration: float,
        rewards: Mapping[str, float] | None,
        automaton: str,
        assistance: Assistance | None,
        render_mode: str | None,
        width: int,
        height: int,
        camera: dict[str, Any] | None = None,
        reward_targets: Mapping[str, float] | None = None,
    ) -> None:
        for label, value in (
            ("physics_timestep", physics_timestep),
            ("control_step", control_step),
            ("episode_duration", episode_duration),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{label} must be positive and finite, got {value}")
        frame_skip = round(control_step / physics_timestep)
        if frame_skip < 1 or abs(frame_skip * physics_timestep - control_step) > 1e-9:
            raise ValueError(
                f"control_step {control_step} must be a multiple of physics_timestep "
                f"{physics_timestep}"
            )
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / control_step)}
        self._rewards = RewardTerms(
            rewards, automaton, dt=control_step, **dict(reward_targets or {})
        )
        if assistance is not None and not callable(getattr(assistance, "wrench", None)):
            raise TypeError("assistance must have a wrench(state) method (controllers.assistance)")
        self._assistance = assistance
        super().__init__(
            model_file(xml, name),
            frame_skip,
            observation_space=Box(-np.inf, np.inf, (observation_size,), np.float32),
            render_mode=render_mode,
            width=width,
            height=height,
            default_camera_config=camera,
        )
        self.action_space = Box(-1.0, 1.0, (n_actions,), np.float32)
        self.episode_duration = float(episode_duration)
        self._max_steps = max(1, round(episode_duration / control_step))
        self._n_actions = n_actions
        self.gait = GaitPhase(self.model)
        self._assisted = (
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, self.assisted_body)
            if self.assisted_body
            else 0
        )
        self._bind_views()
        self._steps = 0
        self._start_x = 0.0

    # Views ----------------------------------------------------------------------------------
    def _bind_views(self) -> None:
        """Keep views into `data` that every step reads: a `data.<field>` access makes a new
        numpy array each time. Subclasses extend it."""
        data = self.data
        self._warnings = [data.warning[w] for w in _UNSTABLE]
        self._ctrl = data.ctrl
        self._qpos = data.qpos
        self._gait_sensors = self.gait.sensors(data)

    # Episode state, for checkpoints ----------------------------------------------------------
    _EPISODE_FIELDS: ClassVar[tuple[str, ...]] = ("_steps", "_start_x")
    """Plain attributes that change within an episode; subclasses extend it."""
    _STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
    """MuJoCo's full physics plus the user inputs (ctrl, applied forces, equality activity)."""

    def episode_state(self) -> dict[str, Any]:
        """The episode mid-way as plain data (lists of floats hold float64 exactly): MuJoCo's
        state (`mj_getState`), the model fields an environment may switch during an episode
        (equality anchors, contact types), the generator, the gait phase, the reward terms, the
        assistance's memory."""
        model, data = self.model, self.data
        physics = np.empty(mujoco.mj_stateSize(model, self._STATE_SPEC))
        mujoco.mj_getState(model, data, physics, self._STATE_SPEC)
        assistance = getattr(self._assistance, "state_dict", None)
        return {
            "physics": physics.tolist(),
            "eq_data": model.eq_data.tolist(),
            "geom_contype": model.geom_contype.tolist(),
            "fields": {name: _python(getattr(self, name)) for name in self._EPISODE_FIELDS},
            "np_random": self.np_random.bit_generator.state,
            "gait": self.gait.state_dict(),
            "rewards": self._rewards.state_dict(),
            "assistance": assistance() if callable(assistance) else None,
        }

    def restore_episode_state(self, state: dict[str, Any]) -> None:
        """Continue the episode of `episode_state()`: the next step is the one that would have
        followed (bit for bit, as the state is MuJoCo's own and mj_step1 is rerun)."""
        model, data = self.model, self.data
        physics = np.array(state["physics"], dtype=np.float64)
        if physics.shape != (mujoco.mj_stateSize(model, self._STATE_SPEC),):
            raise ValueError(f"the state has {physics.size} values; this model's has another size")
        mujoco.mj_setState(model, data, physics, self._STATE_SPEC)
        model.eq_data[:] = np.reshape(state["eq_data"], model.eq_data.shape)
        model.geom_contype[:] = state["geom_contype"]
        for name, value in state["fields"].items():
            setattr(self, name, value)
        self.np_random.bit_generator.state = state["np_random"]
        self.gait.load_state_dict(state["gait"])
        self._rewards.load_state_dict(state["rewards"])
        if state["assistance"] is not None and self._assistance is not None:
            self._assistance.load_state_dict(state["assistance"])
        mujoco.mj_step1(model, data)  # between steps, data holds mj_step1's results
        self._warning_count = sum(w.number for w in self._warnings)

    # The hook ------------------------------------------------------------------------------
    @property
    def assistance(self) -> Assistance | None:
        return self._assistance

    def set_assistance(self, assistance: Assistance | None) -> None:
        """Change (or, with None, remove) the helper; takes effect at the next step."""
        if assistance is not None and not callable(getattr(assistance, "wrench", None)):
            raise TypeError("assistance must have a wrench(state) method (controllers.assistance)")
        self._assistance = assistance
        if assistance is None:
            self.data.xfrc_applied[self._assisted] = 0.0

    @property
    def reward_weights(self) -> dict[str, float]:
        return dict(self._rewards.weights)

    @property
    def automaton(self) -> str:
        return self._rewards.automaton

    def body_state(self) -> BodyState:
        """Position, linear velocity, rotation and angular velocity (world frame) of the
        assisted body's origin, and the episode's time."""
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(
            self.model, self.data, mujoco.mjtObj.mjOBJ_XBODY, self._assisted, velocity, 0
        )
        return BodyState(
            position=self.data.xpos[self._assisted].copy(),
            velocity=velocity[3:],
            time=self.data.time,
            rotation=self.data.xmat[self._assisted].reshape(3, 3).copy(),
            angular_velocity=velocity[:3],
        )

    # Subclass hooks --------------------------------------------------------------------------
    def _apply_action(self, action: list[float]) -> float:
        """Write data.ctrl from the clipped normalised action; return the sum of absolute
        normalised torques."""
        raise NotImplementedError

    def _before_physics(self) -> None:
        """Called after the action is applied, before the physics substeps."""

    def _simulate(self) -> None:
        """The control step's physics substeps."""
        self._advance(self.frame_skip)

    def _advance(self, substeps: int) -> None:
        """`substeps` physics steps from a state whose mj_step1 has run, ending with mj_step1 of
        the new state (module docstring): mj_step2 of the pending substep, whole mj_steps, then
        mj_step1."""
        model, data = self.model, self.data
        mujoco.mj_step2(model, data)
        if substeps > 1:
            mujoco.mj_step(model, data, nstep=substeps - 1)
        mujoco.mj_step1(model, data)

    def _touchdown(self) -> bool | None:
        """Whether the swing foot struck in this step, for an environment that detects heel
        strikes itself; None leaves it to the gait phase's contact rule."""
        return None

    def _gait_updated(self) -> None:
        """Called once the gait phase has taken the feet's contacts, at a reset and after every
        control step, before the observation."""

    def _observation(self) -> NDArray[np.float32]:
        raise NotImplementedError

    def _fallen(self) -> bool:
        raise NotImplementedError

    def _hip_x(self) -> float:
        raise NotImplementedError

    def _stance_foot_x(self) -> float:
        return self.gait.foot_position(self.gait.stance)[0]

    # Gymnasium API ---------------------------------------------------------------------------
    def _begin_episode(self, stance: int) -> NDArray[np.float32]:
        """Call at the end of `reset_model`, once the state is set (and mj_forward has run)."""
        state = self.gait.reset(self._gait_sensors, stance)
        self._gait_updated()
        self._rewards.reset(state, self._hip_x())
        self._steps = 0
        self._start_x = self._stance_foot_x()
        self._warning_count = sum(w.number for w in self._warnings)
        reset = getattr(self._assistance, "reset", None)
        if callable(reset):
            reset()
        return self._observation()

    def _get_reset_info(self) -> dict[str, Any]:
        return self._step_info(False, self._hip_x())

    def _step_info(self, touchdown: bool, hip_x: float) -> dict[str, Any]:
        theta1, theta2, dtheta1, dtheta2 = self.gait.state
        return {
            "theta1": theta1,
            "theta2": theta2,
            "dtheta1": dtheta1,
            "dtheta2": dtheta2,
            "stance": self.gait.stance,
            "touchdown": touchdown,
            "swing_time": self.gait.swing_updates * self.dt if touchdown else 0.0,
            "single_support": self.gait.contacts[0] != self.gait.contacts[1],
            "flight": self.feet_touch and not any(self.gait.contacts),
            "foot_width": abs(self.gait.foot_position(0)[1] - self.gait.foot_position(1)[1]),
            "heading": heading(self.data.xmat[self._assisted]),
            "x_position": hip_x,
            "unstable": False,
        }

    def set_state(self, qpos: NDArray[np.float64], qvel: NDArray[np.float64]) -> None:
        """Gymnasium's `set_state` (qpos, qvel, then mj_forward) without its copies: episodes of
        a falling learner can be a few dozen steps long, so resets count."""
        if qpos.shape != (self.model.nq,) or qvel.shape != (self.model.nv,):
            raise ValueError(
                f"qpos and qvel must have shapes ({self.model.nq},) and ({self.model.nv},), "
                f"got {qpos.shape} and {qvel.shape}"
            )
        self._qpos[:] = qpos
        self.data.qvel[:] = qvel
        mujoco.mj_forward(self.model, self.data)

    def _clip(self, action: Any) -> list[float]:
        if isinstance(action, np.ndarray) and action.ndim == 1:
            values = action.tolist()
        else:
            values = np.asarray(action, dtype=np.float64).ravel().tolist()
        if len(values) != self._n_actions:
            raise ValueError(f"expected an action of {self._n_actions} values, got {len(values)}")
        if not math.isfinite(sum(values)):  # NaN or inf, or finite values summing past 1e308
            for v in values:
                if not math.isfinite(v):
                    raise ValueError(f"action contains NaN or infinite values: {values}")
        return [-1.0 if v < -1.0 else 1.0 if v > 1.0 else v for v in values]

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        clipped = self._clip(action)
        data = self.data
        effort = self._apply_action(clipped)
        if self._assistance is not None:
            force, torque = self._assistance.wrench(self.body_state())
            applied = data.xfrc_applied[self._assisted]
            applied[:3] = force
            applied[3:] = torque
        self._before_physics()
        self._simulate()
        self._steps += 1
        # MuJoCo warns (and resets the state) on any NaN, infinite or huge qpos, qvel or qacc
        warnings = self._warnings
        count = warnings[0].number + warnings[1].number + warnings[2].number
        if count != self._warning_count:
            self._warning_count = count
            return self._unstable_step()
        touchdown = self.gait.update(self._gait_sensors, self._touchdown())
        self._gait_updated()
        state = self.gait.state
        fell = self._fallen()
        truncated = not fell and self._steps >= self._max_steps
        ended = fell or truncated
        travel = self._stance_foot_x() - self._start_x
        hip_x = self._hip_x()
        info = self._step_info(touchdown, hip_x)
        reward = self._rewards(state, hip_x, clipped, effort, fell, travel, ended, info)
        if ended:
            info.update(self._summary(travel))
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, fell, truncated, info

    def _unstable_step(self) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        mujoco.mj_forward(self.model, self.data)  # MuJoCo has reset the state: make it current
        info = self._step_info(False, self._hip_x())
        info["unstable"] = True
        info.update(dict.fromkeys(self._rewards.keys, 0.0))
        info.update(self._summary(self._stance_foot_x() - self._start_x))
        observation = np.nan_to_num(self._observation(), posinf=0.0, neginf=0.0)
        return observation, 0.0, False, True, info

    def _summary(self, distance: float) -> dict[str, Any]:
        """The episode's figures, in `info` at its last step."""
        elapsed = self._steps * self.dt
        return {
            "distance": distance,
            "mean_speed": distance / elapsed,
            "steps_taken": self.gait.touchdowns,
            "cycle_adherence": self._rewards.adherence,
            "episode_time": elapsed,
        }
