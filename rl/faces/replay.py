"""Motions recorded for replay: MuJoCo body poses at every control step of a rollout (or of a
trajectory of configurations), with the parent's force when it helped.

A replay keeps the robot's one description (whose geoms the viewers draw) beside the poses,
so that the meshcat viewer, the video and the figures all show the same recorded motion
instead of each re-running the simulation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from rl.learning.evaluation import Policy, rollout
from robots.description import RobotDescription
from robots.mjcf import mujoco_model, mujoco_state
from robots.registry import ROBOTS, get_robot

__all__ = [
    "Replay",
    "controller_replay",
    "load_trajectory",
    "pose_replay",
    "record_rollout",
    "run_replay",
]


@dataclass(frozen=True)
class Replay:
    """A motion sampled every `dt` seconds; arrays have one row per sample."""

    description: RobotDescription
    model: mujoco.MjModel
    """The MuJoCo model the poses were computed in (for offscreen rendering)."""
    dt: float
    qpos: np.ndarray
    """MuJoCo qpos, (T, nq)."""
    positions: np.ndarray
    """World positions of the description's bodies, in its order, (T, B, 3) (data.xpos)."""
    quaternions: np.ndarray
    """World orientations (w, x, y, z) of the bodies, (T, B, 4) (data.xquat)."""
    states: np.ndarray | None = None
    """Gait state (theta1, theta2, dtheta1, dtheta2), (T, 4); None for a trajectory."""
    forces: np.ndarray | None = None
    """World force of the parent system on `force_body`, (T, 3); None when unassisted."""
    force_body: str | None = None
    contacts: np.ndarray | None = None
    """Whether each foot (left, right) touches the ground, (T, 2); None for a trajectory."""
    feet: np.ndarray | None = None
    """World positions of the feet's gait points (left, right), (T, 2, 3); None for a
    trajectory."""

    @property
    def times(self) -> np.ndarray:
        return self.dt * np.arange(len(self.qpos))

    @property
    def pelvis(self) -> str:
        """The body a camera follows: the registry's pelvis of this robot, else the root."""
        names = [body.name for body in self.description.bodies]
        robot = ROBOTS.get(self.description.name)
        return robot.pelvis if robot and robot.pelvis in names else names[0]

    @property
    def height(self) -> float:
        """Height (m) of the robot's top at the start, the scale a camera frames: the highest
        point of its geoms' bounding spheres (the world's, the floor, left out). Body origins
        alone frame an infant by its pelvis, whose welded torso and head stand above it."""
        data = mujoco.MjData(self.model)
        data.qpos[:] = self.qpos[0]
        mujoco.mj_kinematics(self.model, data)
        robot = self.model.geom_bodyid > 0
        return float((data.geom_xpos[robot, 2] + self.model.geom_rbound[robot]).max())

    def body_positions(self, name: str) -> np.ndarray:
        """(T, 3) world positions of the body called `name`."""
        names = [body.name for body in self.description.bodies]
        return self.positions[:, names.index(name)]


def _poses(data: mujoco.MjData, ids: list[int]) -> tuple[np.ndarray, ...]:
    return data.qpos.copy(), data.xpos[ids].copy(), data.xquat[ids].copy()


def _body_ids(model: mujoco.MjModel, description: RobotDescription) -> list[int]:
    return [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b.name) for b in description.bodies]


def record_rollout(
    env: gym.Env, policy: Policy, description: RobotDescription, seed: int = 0
) -> Replay:
    """One episode of `policy` in a guidewalk walking environment, recorded at every control
    step (the reset state first); the assistance's force is kept when the environment has one."""
    base = env.unwrapped
    model, data = base.model, base.data
    ids = _body_ids(model, description)
    assisted = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base.assisted_body)
    samples, states, forces, contacts, feet = [], [], [], [], []

    def record(info: dict[str, Any]) -> None:
        gait = base.gait
        samples.append(_poses(data, ids))
        states.append([info[k] for k in ("theta1", "theta2", "dtheta1", "dtheta2")])
        forces.append(data.xfrc_applied[assisted, :3].copy())
        contacts.append(gait.contacts)
        feet.append((gait.foot_position(0), gait.foot_position(1)))

    rollout(env, policy, seed, observe=record)
    qpos, positions, quaternions = (np.array(column) for column in zip(*samples, strict=True))
    helped = base.assistance is not None
    return Replay(
        description,
        model,
        base.dt,
        qpos,
        positions,
        quaternions,
        states=np.array(states),
        forces=np.array(forces) if helped else None,
        force_body=base.assisted_body if helped else None,
        contacts=np.array(contacts, dtype=bool),
        feet=np.array(feet),
    )


def pose_replay(description: RobotDescription, configurations: np.ndarray, dt: float) -> Replay:
    """The poses of Pinocchio configurations q (one per row, `dt` apart), computed in the
    description's own MuJoCo model."""
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    model = mujoco_model(description)
    if configurations.shape[1] != model.nq:
        raise ValueError(
            f"{description.name} has {model.nq} configuration coordinates, the trajectory "
            f"{configurations.shape[1]}"
        )
    data = mujoco.MjData(model)
    ids = _body_ids(model, description)
    samples = []
    for q in configurations:
        data.qpos[:] = mujoco_state(description, q, np.zeros(model.nv))[0]
        mujoco.mj_kinematics(model, data)
        samples.append(_poses(data, ids))
    qpos, positions, quaternions = (np.array(column) for column in zip(*samples, strict=True))
    return Replay(description, model, dt, qpos, positions, quaternions)


def load_trajectory(path: str | Path) -> np.ndarray:
    """Configurations q, one per row, from a .npy file or a text file (.csv: comma-separated)."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no trajectory file {path}")
    if path.suffix == ".npy":
        return np.atleast_2d(np.load(path))
    return np.atleast_2d(np.loadtxt(path, delimiter="," if path.suffix == ".csv" else None))


def run_replay(
    run_dir: str | Path,
    seed: int = 0,
    assistance: tuple[float, float] | None = None,
    best: bool = False,
) -> Replay:
    """A rollout of a training run's final (or, with `best`, best) policy from the start that
    `guidewalk evaluate --seed SEED` takes first: unassisted, or helped by the run's parent
    system at strength `assistance` = (balance, propulsion)."""
    from rl.learning.config import env_description
    from rl.learning.evaluation import make_evaluation_env
    from rl.learning.run_dir import RunDir
    from rl.learning.trainer import parent_system

    agent, config = RunDir(run_dir).load_policy(best=best)
    env = make_evaluation_env(config)
    if assistance is not None:
        if config.parent != "tuned":  # the stepping guide helps through actions, not forces
            env.close()
            raise ValueError(f"{run_dir} was trained without a parent system to assist with")
        parent = parent_system(config, env)
        parent.strength = np.asarray(assistance, dtype=float)
        env.unwrapped.set_assistance(parent)
    try:
        description = env_description(env) or get_robot(config.robot).description()
        return record_rollout(env, lambda obs: agent.predict(obs)[0], description, seed)
    finally:
        env.close()


def controller_replay(robot: str, seed: int = 0) -> Replay:
    """A walk of `robot`'s stepping controller with its tuned gains, unassisted, from the start
    that `guidewalk baseline ROBOT --seed SEED` takes first."""
    from rl.learning.baselines import SteppingPolicy, stepping_env
    from rl.learning.config import env_description

    env = stepping_env(robot)
    try:
        policy = SteppingPolicy(env)
        description = env_description(env) or get_robot(robot).description()
        return record_rollout(env, policy, description, seed)
    finally:
        env.close()
