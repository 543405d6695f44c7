"""The stepping guide: the stepping controller as the parent's help, blended into the actions.

A run with `TrainConfig(parent="stepping")` (Model gb+or, `rl.learning.experiment`) trains with no
forces on the pelvis; instead, the environment executes

    a = (1 - b) a_policy + b a_controller,

a_policy the learner's action with its exploration noise, a_controller the stepping controller's
for the same state (`rl.learning.baselines.SteppingPolicy`), and b in [0, 1] the guide's share,
which the run's schedule withdraws as it withdraws the pelvis forces (`guide_share`). The
executed action is the one the replay buffer stores, so that the off-policy learner learns from
the guided actions; evaluation is the policy alone, as for every run.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from rl.learning.baselines import SteppingPolicy

__all__ = ["SteppingGuide", "guide_share"]


def guide_share(x: ArrayLike, x0: ArrayLike) -> float:
    """The guide's share at assistance x of a schedule that starts at x0: |x| / |x0|, the
    fraction of the initial help left (0 when x0 is no help)."""
    # the norm rather than x's first component: the 3D robots' x0 is (0, 1), no balance at all
    scale = float(np.linalg.norm(x0))
    return min(1.0, float(np.linalg.norm(x)) / scale) if scale > 0.0 else 0.0


class SteppingGuide:
    """The stepping controller of `env` (a legged environment in the position action mode, with
    tuned stepping gains) guiding a policy there with share `share`."""

    def __init__(self, env: gym.Env, share: float = 1.0) -> None:
        self.policy = SteppingPolicy(env)
        self.share = share

    @property
    def share(self) -> float:
        return self._share

    @share.setter
    def share(self, value: float) -> None:
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"the guide's share must lie in [0, 1], got {value}")
        self._share = float(value)

    def blend(self, obs: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The action to execute for the policy's `action` at `obs`, the environment's current
        state: the blend of the two, the policy's own once the share is 0."""
        if self._share == 0.0:  # the help is gone: the controller need not run
            return action
        guided = self.policy(obs)
        return ((1.0 - self._share) * action + self._share * guided).astype(np.float32)

    def state_dict(self) -> dict[str, Any]:
        """The controller's state machine mid-walk (the share is the schedule's)."""
        return self.policy.controller.state_dict()

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.policy.controller.load_state_dict(state)
