"""How much Python an environment step adds to its physics.

`overhead = physics_steps_per_s / env_steps_per_s`, where an env step is `env.step` with a
random action (episodes reset as they end; the reset time is counted) on the environment as a
user gets it from `gym.make` (its wrappers included) and a physics step is the `frame_skip`
MuJoCo substeps inside it. `wrapper_overhead` is the wrapped env's time over the unwrapped
env's: what gymnasium's wrappers (PassiveEnvChecker, OrderEnforcing) add. Each repeat runs the
same actions from the same seed three times, so that all runs see the same states and contacts
(checked): the first, as it is, gives the env time; the second, unwrapped, the bare env time;
the third, with every MuJoCo step call timed, the physics time, so that the timer's own cost
(about 0.3 us a call) is in neither. The environments split the substeps at
mj_step's mj_step1/mj_step2 seam (`rl.envs.walker`), so the physics is the time spent in mj_step,
mj_step1 and mj_step2: the same work as `mj_step(nstep=frame_skip)`, bit for bit, but for one
extra mj_step1 when the compass's pins swap at a heel strike or its contacts change, which
counts as physics too. The target is overhead <= 1.2.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

__all__ = ["benchmark"]

_PHYSICS = ("mj_step", "mj_step1", "mj_step2")


def benchmark(
    env_id: str, steps: int = 20_000, seed: int = 0, repeats: int = 5, **kwargs: Any
) -> dict[str, float]:
    """Env steps per second with random actions against physics steps per second, each the
    best of `repeats` runs (timings on a shared machine are noisy)."""
    import rl  # noqa: F401  (registers the environments)

    if steps < 1 or repeats < 1:
        raise ValueError(f"steps and repeats must be at least 1, got {steps} and {repeats}")
    env = gym.make(env_id, **kwargs)
    bare = env.unwrapped
    try:
        env.action_space.seed(seed)
        actions = np.array([env.action_space.sample() for _ in range(steps)])
        physics_time = 0.0

        def timed(function: Callable[..., None]) -> Callable[..., None]:
            def call(*args: Any, **kw: Any) -> None:
                nonlocal physics_time
                start = time.perf_counter()
                function(*args, **kw)
                physics_time += time.perf_counter() - start

            return call

        functions = {name: getattr(mujoco, name) for name in _PHYSICS}
        runs = []
        for _ in range(repeats):
            env_time = _run(env, actions, seed)
            end_state = bare.data.qpos.copy()
            bare_time = _run(bare, actions, seed)
            physics_time = 0.0
            try:
                for name, function in functions.items():
                    setattr(mujoco, name, timed(function))
                _run(bare, actions, seed)
            finally:
                for name, function in functions.items():
                    setattr(mujoco, name, function)
            if not np.array_equal(bare.data.qpos, end_state):
                raise RuntimeError(f"{env_id} did not repeat its run: the benchmark needs that")
            runs.append((env_time, bare_time, physics_time))
        # the best of each: a ratio picked across separate runs would favour lucky pairs
        env_time, bare_time, physics_time = (min(run[i] for run in runs) for i in range(3))
        frame_skip = bare.frame_skip
    finally:
        env.close()
    return {
        "env_steps_per_s": steps / env_time,
        "physics_steps_per_s": steps / physics_time,
        "overhead": env_time / physics_time,
        "wrapper_overhead": env_time / bare_time,
        "frame_skip": float(frame_skip),
    }


def _run(env: gym.Env, actions: np.ndarray, seed: int) -> float:
    env.reset(seed=seed)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - start


if __name__ == "__main__":  # python -m rl.faces.bench [ENV_ID ...]
    import sys

    import rl

    for env_id in sys.argv[1:] or [i for i in rl.ENV_IDS if "MIMo" not in i]:
        figures = benchmark(env_id)
        print(
            f"{env_id:28s} env {figures['env_steps_per_s']:8.0f}/s  physics "
            f"{figures['physics_steps_per_s']:8.0f}/s  overhead {figures['overhead']:.2f}"
        )
