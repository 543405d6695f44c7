"""The passive compass walker in MuJoCo against the analytic one: does `guidewalk/Compass-v0`
walk the toolbox's limit cycle?"""

from __future__ import annotations

from typing import Any

import numpy as np

from rl.envs.compass import CompassEnv
from toolbox.compass import CompassWalker
from toolbox.limit_cycle import LimitCycle

__all__ = ["passive_mujoco_walk"]


def passive_mujoco_walk(
    walker: CompassWalker,
    cycle: LimitCycle,
    steps: int = 20,
    physics_timestep: float = 0.001,
    pin_stance_foot: bool = True,
) -> dict[str, Any]:
    """Start the unactuated MuJoCo compass at the analytic fixed point (just after heel strike)
    on the walker's slope and let it walk `steps` steps, or until it falls. `pin_stance_foot`
    chooses the foot model (see `rl.envs.compass.CompassEnv`).

    Returns the steps walked, their mean period (s: the time of the last heel strike over the
    number of steps, timed to the 0.01 s control step, so within 0.01 / steps), the analytic
    period and the relative error, the distance walked by the stance foot (m, along x) and
    whether the walk ended early.
    """
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    env = CompassEnv(
        walker.params,
        walker.slope,
        rewards={},
        torque_range=(0.0, 0.0),
        start_state=cycle.fixed_point,
        physics_timestep=physics_timestep,
        pin_stance_foot=pin_stance_foot,
        episode_duration=2.0 * steps * cycle.period + 1.0,
    )
    try:
        env.reset(seed=0)
        action = np.zeros(2, dtype=np.float32)
        strikes: list[float] = []
        info: dict[str, Any] = {}
        while len(strikes) < steps:
            _, _, terminated, truncated, info = env.step(action)
            if info["touchdown"]:
                strikes.append(env.data.time)
            if terminated or truncated:
                break
        distance = env.gait.foot_position(env.gait.stance)[0]
    finally:
        env.close()
    mean_period = strikes[-1] / len(strikes) if strikes else float("nan")
    return {
        "steps": len(strikes),
        "mean_period": mean_period,
        "analytic_period": cycle.period,
        "period_rel_error": (mean_period - cycle.period) / cycle.period,
        "distance": distance,
        "fell": bool(info.get("unstable")) or len(strikes) < steps,
    }
