"""Model-based baselines an RL policy has to beat: Harnack et al.'s virtual-gravity walker, run in
the MuJoCo environment `guidewalk/Compass-v0` (registered by importing `rl`, which importing this
module does) and, for comparison, on the analytic hybrid model; and the jointed bipeds' stepping
controller (`controllers.stepping`), run as a policy of their environments and judged as a
learned policy is, from many perturbed starts against the robot's gait band.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict
from typing import Any

import gymnasium as gym
import numpy as np

from controllers.parent import body_properties
from controllers.stepping import SteppingController, SteppingGains, load_gains
from controllers.virtual_gravity import VirtualGravityController, walk_distance_10s
from rl.learning.config import TrainConfig, env_description
from rl.learning.evaluation import (
    Policy,
    body_mass,
    evaluate_policy,
    make_evaluation_env,
    summarise,
)
from rl.profiles import profile
from robots.registry import get_robot
from toolbox.compass import CompassWalker

__all__ = [
    "ENV_ID",
    "SteppingPolicy",
    "compass_baseline",
    "legged_baseline",
    "mujoco_walk",
    "normalised_action",
    "stepping_env",
    "stepping_rollouts",
]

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


class SteppingPolicy:
    """The stepping controller (`controllers.stepping`) of `env`'s robot as a policy of `env`
    (a legged environment in the position action mode): observation -> action, reading the
    state from the environment's MuJoCo data and restarting its state machine at each
    episode's first step. `gains` default to the robot's tuned ones."""

    def __init__(self, env: gym.Env, gains: SteppingGains | None = None) -> None:
        self.env = base = env.unwrapped
        gains = gains if gains is not None else load_gains(base.robot)
        body = body_properties(base.robot, env_description(env))
        self.controller = SteppingController(
            base.model, get_robot(base.robot).foot_sites, gains, body.com_height, body.gravity
        )

    def __call__(self, _: np.ndarray) -> np.ndarray:
        base, controller = self.env, self.controller
        if base._steps == 0:
            controller.reset(base.gait.stance)
        targets = controller.targets(base.data, base.gait.contacts, base.dt)
        return base.position_action(targets)


def stepping_env(robot: str) -> gym.Env:
    """The unassisted evaluation environment of `robot` (its profile's, Model p+or's reward,
    the evaluation's start noise) that the stepping controller is judged in."""
    return make_evaluation_env(TrainConfig(robot=robot))


def stepping_rollouts(
    env: gym.Env,
    gains: SteppingGains | None = None,
    episodes: int = 20,
    seed: int = 0,
    push: float = 0.0,
    alternate: bool = False,
    action_noise: float = 0.0,
) -> dict[str, Any]:
    """`summarise` of the stepping controller's walks in `env` (`stepping_env`) from `episodes`
    starts, pushed with `push` N s (with `alternate`, the second half only, from other
    starts; a single start is not pushed), with Gaussian noise of `action_noise` on each
    action (clipped to the action space), as a learner's exploration would add it."""
    base = env.unwrapped
    policy = SteppingPolicy(env, gains)
    if action_noise > 0.0:
        policy = _noisy(policy, env.action_space, action_noise, seed)
    if alternate and push > 0.0 and episodes > 1:
        calm = evaluate_policy(env, policy, (episodes + 1) // 2, seed)
        pushed = evaluate_policy(env, policy, episodes // 2, seed + episodes, push)
        rollouts = calm + pushed
    else:
        rollouts = evaluate_policy(env, policy, episodes, seed, push)
    band = profile(base.robot).gait_band
    mass = body_mass(base.robot, env)
    return summarise(rollouts, mass, band, base.episode_duration)


def _noisy(policy: Policy, space: gym.spaces.Box, sigma: float, seed: int) -> Policy:
    """`policy` with Gaussian noise of `sigma` on its actions, clipped to `space`."""
    rng = np.random.default_rng(seed + 30_000)

    def noisy(obs: np.ndarray) -> np.ndarray:
        action = policy(obs) + sigma * rng.standard_normal(space.shape)
        return np.clip(action, space.low, space.high).astype(np.float32)

    return noisy


def legged_baseline(
    robot: str, episodes: int = 20, push: float = 2.0, seed: int = 0, action_noise: float = 0.0
) -> dict[str, Any]:
    """The stepping controller with `robot`'s tuned gains from `episodes` perturbed starts,
    unpushed and pushed with `push` N s (`evaluate_policy`'s pushes), with `action_noise`
    (`stepping_rollouts`), for `guidewalk baseline ROBOT --json`: each a `summarise` result
    with the band's verdict."""
    env = stepping_env(robot)
    try:
        gains = load_gains(robot)
        result = {
            "robot": robot,
            "controller": "stepping",
            "gains": asdict(gains),
            "action_noise": action_noise,
            "walk": stepping_rollouts(env, gains, episodes, seed, action_noise=action_noise),
        }
        if push > 0.0:
            result["pushed"] = stepping_rollouts(
                env, gains, episodes, seed, push, action_noise=action_noise
            )
            result["push"] = push
    finally:
        env.close()
    return result
