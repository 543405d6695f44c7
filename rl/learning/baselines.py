"""Model-based baselines an RL policy has to beat: Harnack et al.'s virtual-gravity walker, run in
the MuJoCo environment `guidewalk/Compass-v0` (registered by importing `rl`, which importing this
module does) and, for comparison, on the analytic hybrid model.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from controllers.virtual_gravity import VirtualGravityController, walk_distance_10s
from toolbox.compass import CompassWalker

__all__ = ["ENV_ID", "compass_baseline", "mujoco_walk", "normalised_action"]

ENV_ID = "guidewalk/Compass-v0"
STATE_KEYS = ("theta1", "theta2", "dtheta1", "dtheta2")
"""The state in `info`, in full precision (the observation is float32)."""


def normalised_action(u: np.ndarray, torque_range: Sequence[float]) -> np.ndarray:
    """Actuator torques (N m) as the environment's action: the inverse of its linear map of
    [-1, 1] onto `torque_range` (low -> -1, high -> +1)."""
    low, high = (float(v) for v in torque_range)
    if high == low:  # every action gives the same torque
        return np.zeros(len(u), dtype=np.float32)
    return ((2.0 * np.asarray(u) - (low + high)) / (high - low)).astype(np.float32)


def mujoco_walk(
    controller: VirtualGravityController, duration: float = 10.0, **env_kwargs: Any
) -> dict[str, float | int | bool]:
    """One episode of `controller` in the MuJoCo compass from the environment's start state
    (Harnack et al.'s by default), on the controller's walker and with its actuator range.

    Returns the same figures as `controllers.virtual_gravity.Walk`: hip travel and stance-foot
    travel (m), heel strikes, whether it fell (the environment's fall: hip below 0.5 m unless
    `fall_height` says otherwise) and the time walked (s); and whether MuJoCo went unstable.
    """
    walker = controller.walker
    env = gym.make(
        ENV_ID,
        params=walker.params,
        slope=walker.slope,
        torque_range=controller.u_range,
        episode_duration=duration,
        **env_kwargs,
    )
    try:
        _, info = env.reset(seed=0)
        start = info["x_position"]
        terminated = truncated = False
        while not (terminated or truncated):
            u = controller.actuator_torques(np.array([info[k] for k in STATE_KEYS]))
            _, _, terminated, truncated, info = env.step(normalised_action(u, controller.u_range))
    finally:
        env.close()
    return {
        "hip_distance": float(info["x_position"] - start),
        "foot_distance": float(info["distance"]),
        "steps": int(info["steps_taken"]),
        "fell": bool(terminated),
        "duration": float(info["episode_time"]),
        "unstable": bool(info["unstable"]),
    }


def compass_baseline(virtual_slope: float = 0.07) -> dict[str, dict[str, float | int | bool]]:
    """Harnack et al.'s virtual-gravity baseline (10 s from their start state, flat ground, the
    harnack walker, u in [-2, 0] N m) on the analytic model and in MuJoCo, for
    `guidewalk baseline compass --json`."""
    walker = CompassWalker("harnack")
    controller = VirtualGravityController(walker, virtual_slope)
    return {
        "analytic": walk_distance_10s(controller, walker).as_dict(),
        "mujoco": mujoco_walk(controller),
    }
