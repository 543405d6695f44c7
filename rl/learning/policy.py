"""A trained policy for acting: the actor network alone.

Evaluating, viewing or shipping a policy needs mu(s) and nothing else, so `Policy.load` builds
the actor only: no critic, no optimiser, no replay buffer (a learner's is 1M rows), and no
process-wide torch setting (a learner sets torch's threads for training's sake). It reads
both kinds of policy file:

| file                       | holds                                         | written by          |
| -------------------------- | --------------------------------------------- | ------------------- |
| a learner's (`DDPG.save`)  | config, sizes, seed, networks, optimisers,    | the trainer:        |
|                            | noise and counters                            | policy.pt and       |
|                            |                                               | best_policy.pt      |
| a policy's (`Policy.save`) | `POLICY_FORMAT`, sizes, hidden widths, the    | shipped policies    |
|                            | actor's weights: a few tens of KB             | (`rl.learning.      |
|                            |                                               | pretrained`)        |

`read_networks` gives a file's actor weights and, where the file keeps one, its critic's:
what a fine-tuned run starts from (`rl.learning.fine_tuning`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray

from rl.learning.ddpg import MLP

__all__ = ["POLICY_FORMAT", "Networks", "Policy", "read_networks"]

POLICY_FORMAT = 1
"""Version of the actor-only file `Policy.save` writes."""


@dataclass(frozen=True)
class Networks:
    """The networks a policy file holds, as state dicts."""

    obs_dim: int
    act_dim: int
    hidden: tuple[int, ...]
    actor: dict[str, torch.Tensor]
    critic: dict[str, torch.Tensor] | None
    """The critic(s) of a learner's file (`DDPG.critic`'s state dict); None in a policy's."""


def read_networks(path: str | Path) -> Networks:
    """The networks of a learner's or a policy's file (read with `weights_only`: loading it
    runs no code); ValueError for a file that is neither."""
    saved = torch.load(path, weights_only=True)
    if not isinstance(saved, dict):
        raise ValueError(f"{path} is not a guidewalk policy file")
    if "state" in saved:  # a learner's
        obs_dim, act_dim = saved["dims"]
        state = saved["state"]
        hidden = tuple(saved["config"]["hidden"])
        return Networks(obs_dim, act_dim, hidden, state["actor"], state["critic"])
    if saved.get("policy_format") != POLICY_FORMAT:
        raise ValueError(
            f"{path} is not a guidewalk policy file (policy format "
            f"{saved.get('policy_format')!r}; this guidewalk reads {POLICY_FORMAT})"
        )
    obs_dim, act_dim = saved["dims"]
    return Networks(obs_dim, act_dim, tuple(saved["hidden"]), saved["actor"], None)


class Policy:
    """mu(s) of a trained actor, behind the `predict` of guidewalk's learners.

    Parameters
    ----------
    actor
        The actor network (an `MLP` with a tanh output); the policy keeps it, not a copy.
    """

    def __init__(self, actor: MLP) -> None:
        self.actor = actor
        first, last = actor.layers[0], actor.layers[-1]
        self.obs_dim, self.act_dim = first.in_features, last.out_features
        self.hidden = tuple(layer.out_features for layer in actor.layers[:-1])

    @classmethod
    def load(cls, path: str | Path) -> Policy:
        """The policy of a learner's or a policy's file (see the module docstring)."""
        return cls.of(read_networks(path))

    @classmethod
    def of(cls, networks: Networks) -> Policy:
        """The policy of `networks`' actor."""
        # the weights are overwritten at once: any generator will do for the skeleton
        actor = MLP(
            networks.obs_dim, networks.hidden, networks.act_dim, torch.Generator(), tanh=True
        )
        actor.load_state_dict(networks.actor)
        return cls(actor)

    def save(self, path: str | Path) -> None:
        """Write the actor's weights and sizes (a policy's file)."""
        torch.save(
            {
                "policy_format": POLICY_FORMAT,
                "dims": (self.obs_dim, self.act_dim),
                "hidden": self.hidden,
                "actor": self.actor.state_dict(),
            },
            path,
        )

    def predict(
        self, obs: ArrayLike, deterministic: bool = True
    ) -> tuple[NDArray[np.float32], None]:
        """(mu(obs), None) for one observation or a batch: `DDPG.predict`'s signature and
        numbers (the same network, bit for bit)."""
        return self.actor.on_array(obs), None
