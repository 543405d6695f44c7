"""What a robot is (mass, leg length, joints, the torques it needs to stand) and a check that its
Pinocchio and MuJoCo models, both made from its one description, have the same dynamics."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from robots.description import RobotDescription
from robots.mjcf import mujoco_model, mujoco_state, velocity_map
from robots.registry import Robot, get_robot

__all__ = ["analyze_robot", "mujoco_check", "random_state"]


def analyze_robot(name: str, states: int = 10, seed: int = 0) -> dict[str, Any]:
    """Total mass (kg); leg length (m), the height of the pelvis origin above the lowest foot
    site with every joint at zero (straight legs for all of guidewalk's robots); the CoM height
    (m) in the standing configuration; each joint with its range and torque limit; the torque
    each actuated joint needs to hold the standing configuration against gravity (N m) with the
    weight shared equally by the foot sites as vertical point forces; and `mujoco_check`."""
    robot = get_robot(name)
    description = robot.description()
    model = description.pinocchio_model()
    data = model.createData()
    q = robot.standing_configuration(description)
    torques = _standing_torques(robot, description, model, q)
    return {
        "robot": robot.name,
        "dof": model.nv,
        "total_mass": description.total_mass,
        "leg_length": _leg_length(robot, model),
        "standing_com_height": float(pin.centerOfMass(model, data, q)[2]),
        "standing_configuration": q,
        "joints": [
            {
                "name": joint.name,
                "kind": joint.kind,
                "range": joint.range,
                "torque_limit": joint.torque_limit,
            }
            for joint in description.joints
        ],
        "standing_gravity_torques": {
            joint.name: float(torques[model.joints[model.getJointId(joint.name)].idx_v])
            for joint in description.joints
            if joint.torque_limit is not None
        },
        "mujoco_check": mujoco_check(description, states=states, seed=seed),
    }


def mujoco_check(
    robot: Robot | RobotDescription, states: int = 10, seed: int = 0
) -> dict[str, float | int]:
    """Largest relative disagreement between Pinocchio and MuJoCo at random states.

    At each state (`random_state`) MuJoCo's mass matrix (mj_fullM of qM) and bias (qfrc_bias,
    Coriolis, centrifugal and gravity forces) are compared with Pinocchio's, carried into
    MuJoCo's coordinates: M = T^T M_pin T with M_pin from CRBA, symmetrised, and
    b = T^T RNEA(q, v, dT/dt qvel), where v = T qvel (`robots.mjcf.velocity_map`). The RNEA
    acceleration is zero without free joints; with one it is the -omega x v_linear that turning
    the body frame adds to the body-frame linear velocity while its world velocity stays constant.
    The relative error of A against the reference B is max|A - B| / max|B| over all entries and
    states (max|B| > 0 always: M is positive definite, and b holds gravity).
    """
    description = robot.description() if isinstance(robot, Robot) else robot
    model = description.pinocchio_model()
    data = model.createData()
    mj_model = mujoco_model(description, floor=False)
    mj_data = mujoco.MjData(mj_model)
    rng = np.random.default_rng(seed)
    error_m = error_b = 0.0
    for _ in range(states):
        q, v = random_state(description, rng)
        mj_data.qpos[:], mj_data.qvel[:] = mujoco_state(description, q, v)
        mujoco.mj_forward(mj_model, mj_data)
        mass_matrix = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(mj_model, mj_data, mass_matrix)
        t = velocity_map(description, q)
        upper = pin.crba(model, data, q)
        expected_m = t.T @ (np.triu(upper) + np.triu(upper, 1).T) @ t
        expected_b = t.T @ pin.rnea(model, data, q, v, _frame_rotation_drift(description, v))
        error_m = max(error_m, _relative_error(mass_matrix, expected_m))
        error_b = max(error_b, _relative_error(mj_data.qfrc_bias, expected_b))
    return {"max_rel_error_M": error_m, "max_rel_error_bias": error_b, "states": states}


def random_state(
    description: RobotDescription, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """A Pinocchio (q, v): joints uniform in their range (hinges without one in [-pi, pi], slides
    in [-1, 1] m), free joints at a uniform position in [-1, 1]^3 m and a uniformly random
    orientation, and v standard normal."""
    q: list[float] = []
    for joint in description.joints:
        if joint.kind == "free":
            quat = rng.normal(size=4)
            q += [*rng.uniform(-1.0, 1.0, 3), *(quat / np.linalg.norm(quat))]
        elif joint.range is not None:
            q.append(rng.uniform(*joint.range))
        else:
            q.append(rng.uniform(-np.pi, np.pi) if joint.kind == "hinge" else rng.uniform(-1, 1))
    return np.array(q), rng.normal(size=description.nv)


def _standing_torques(
    robot: Robot, description: RobotDescription, model: pin.Model, q: np.ndarray
) -> np.ndarray:
    """tau = g(q) - sum_i J_i^T f_i with f_i = (0, 0, m g / n) at each of the n foot sites."""
    data = model.createData()
    torques = pin.computeGeneralizedGravity(model, data, q).copy()
    pin.computeJointJacobians(model, data, q)
    weight = description.total_mass * np.linalg.norm(model.gravity.linear)
    support = np.array([0.0, 0.0, weight / len(robot.foot_sites)])
    for site in robot.foot_sites:
        jacobian = pin.getFrameJacobian(
            model, data, model.getFrameId(site), pin.LOCAL_WORLD_ALIGNED
        )
        torques -= jacobian[:3].T @ support
    return torques


def _leg_length(robot: Robot, model: pin.Model) -> float:
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    height = [data.oMf[model.getFrameId(name)].translation[2] for name in robot.foot_sites]
    return float(data.oMf[model.getFrameId(robot.pelvis)].translation[2] - min(height))


def _frame_rotation_drift(description: RobotDescription, v: np.ndarray) -> np.ndarray:
    """dT/dt qvel: on each free joint's linear block, -omega x v_linear (body frame)."""
    drift = np.zeros_like(v)
    index = 0
    for joint in description.joints:
        if joint.kind == "free":
            drift[index : index + 3] = -np.cross(v[index + 3 : index + 6], v[index : index + 3])
        index += joint.nv
    return drift


def _relative_error(actual: np.ndarray, reference: np.ndarray) -> float:
    return float(np.abs(actual - reference).max() / np.abs(reference).max())
