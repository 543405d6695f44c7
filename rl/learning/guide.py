"""The stepping guide: the stepping controller as the parent's help, in the actions or the reward.

A run with `TrainConfig(parent="stepping")` trains with no forces on the pelvis; instead the
stepping controller (`rl.learning.baselines.SteppingPolicy`) proposes a_controller for each state
and the guide's share b in [0, 1], which the run's schedule withdraws as it withdraws the pelvis
forces (`guide_share`), sets how much it counts. With `TrainConfig.imitation` 0 (Model gb+or,
`rl.learning.experiment`) the environment executes the blend

    a = (1 - b) a_policy + b a_controller,

a_policy the learner's action with its exploration noise, and the replay buffer stores the
executed action, so that the off-policy learner learns from the guided actions. With imitation
w > 0 (Model gi+or) the policy's own action is executed and the reward adds

    w b exp(-mean((a_policy - a_controller)^2) / IMITATION_WIDTH^2),

DeepMimic's form of an imitation reward over the controller's joint targets: up to w a step
while the help lasts, nothing once it is gone. Evaluation is the policy alone, as for every run.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from rl.learning.baselines import SteppingPolicy

__all__ = ["IMITATION_WIDTH", "SteppingGuide", "closeness", "guide_share"]

IMITATION_WIDTH = 0.2
"""The action distance (in the action space's [-1, 1] units, root mean square over the joints)
at which the imitation term falls to 1/e of its most: the controller's action plus the 3D
profiles' exploration noise (0.05) keeps 0.94 of it, a uniformly random action 2e-4 or less."""


def guide_share(x: ArrayLike, x0: ArrayLike) -> float:
    """The guide's share at assistance x of a schedule that starts at x0: |x| / |x0|, the
    fraction of the initial help left (0 when x0 is no help)."""
    # the norm rather than x's first component: the 3D robots' x0 is (0, 1), no balance at all
    scale = float(np.linalg.norm(x0))
    return min(1.0, float(np.linalg.norm(x)) / scale) if scale > 0.0 else 0.0


def closeness(action: np.ndarray, target: np.ndarray) -> float:
    """exp(-mean((action - target)^2) / IMITATION_WIDTH^2): 1 for the same action, towards 0
    as they part."""
    difference = np.asarray(action, dtype=float) - np.asarray(target, dtype=float)
    return float(np.exp(-np.mean(difference * difference) / IMITATION_WIDTH**2))


class SteppingGuide:
    """The stepping controller of `env` (a legged environment in the position action mode, with
    tuned stepping gains) guiding a policy there with share `share`: by blending its action into
    the policy's or, with `imitation` w > 0, by paying up to w a step for the policy's closeness
    to it."""

    def __init__(self, env: gym.Env, share: float = 1.0, imitation: float = 0.0) -> None:
        if imitation < 0.0:
            raise ValueError(f"the imitation term's weight must be at least 0, got {imitation}")
        self.policy = SteppingPolicy(env)
        self.share = share
        self.imitation = float(imitation)

    @property
    def share(self) -> float:
        return self._share

    @share.setter
    def share(self, value: float) -> None:
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"the guide's share must lie in [0, 1], got {value}")
        self._share = float(value)

    def guide(self, obs: np.ndarray, action: np.ndarray) -> tuple[np.ndarray, float]:
        """For the policy's `action` at `obs`, the environment's current state: the action to
        execute (the blend, or with imitation the policy's own) and the reward to add (the
        imitation term, or 0); the policy's own action and 0 once the share is 0."""
        if self._share == 0.0:  # the help is gone: the controller need not run
            return action, 0.0
        guided = self.policy(obs)
        if self.imitation > 0.0:
            return action, self.imitation * self._share * closeness(action, guided)
        return ((1.0 - self._share) * action + self._share * guided).astype(np.float32), 0.0

    def state_dict(self) -> dict[str, Any]:
        """The controller's state machine mid-walk (the share is the schedule's)."""
        return self.policy.controller.state_dict()

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        self.policy.controller.load_state_dict(state)
