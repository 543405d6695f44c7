"""The stepping controller cloned into an actor by DAgger: the warm start of Model g+or.

Guided policy search, which the paper cites for a parent's help, first fits the policy to a
controller's actions; fitted on the controller's own walks alone, an actor falls within a
second from every start, as its small errors take it where the controller never went. DAgger
(Ross, Gordon & Bagnell 2011) labels those states too: round i executes the controller's action
with probability `CloneConfig.mixing` ** i and the clone's otherwise, the controller labels
every visited state with the action it would take there (its state machine running along), and
the clone is fitted again to all the labels so far.

What the controller knows beyond the state, where in its step it is, the actor sees through the
environment's step phase (`rl.envs.legged.LeggedEnv`'s `observe_step_phase`, which the 3D
profiles turn on); without it the clone does not walk (docs/experiments/infant_3d.md, "Cloning
the controller").

The fit standardises the observations and folds the standardisation into the first layer, so
the clone is an ordinary actor of `rl.learning.ddpg` (`MLP`, tanh output) of the run's sizes,
which DDPG then fine-tunes (`TrainConfig.init = "stepping"`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray
from torch import Tensor
from tqdm import tqdm

from rl.learning.baselines import SteppingPolicy
from rl.learning.ddpg import MLP

__all__ = ["Clone", "CloneConfig", "clone_stepping"]

SEED_OFFSET = 40_000
"""The cloning episodes start from seed + SEED_OFFSET + k, apart from training's and the
evaluations' starts."""


@dataclass(frozen=True)
class CloneConfig:
    """Settings of `clone_stepping`."""

    teacher_episodes: int = 20
    """Episodes of the controller's own walk, the first labels."""
    rounds: int = 20
    """DAgger rounds after the first fit."""
    episodes: int = 10
    """Episodes per round."""
    mixing: float = 0.5
    """Round i (from 1) executes the controller's action with probability mixing ** i."""
    epochs: int = 150
    """Passes over the labels of the first fit."""
    refit_epochs: int = 40
    """Passes over all the labels at each round's fit, from the last round's clone."""
    lr: float = 1e-3
    """Adam's step size, cosine-annealed to 0 over each fit."""
    batch_size: int = 256
    """Minibatch size of the fit."""

    def __post_init__(self) -> None:
        for name in ("teacher_episodes", "episodes", "epochs", "refit_epochs", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.rounds < 0:
            raise ValueError(f"rounds must be at least 0, got {self.rounds}")
        if not 0.0 <= self.mixing <= 1.0:
            raise ValueError(f"mixing must lie in [0, 1], got {self.mixing}")


@dataclass
class Clone:
    """A cloned actor and how the cloning went."""

    actor: dict[str, Tensor]
    """The state dict of an `MLP` actor (raw observations in, tanh actions out)."""
    rounds: list[dict[str, float]]
    """Per fit (the first, then each round's): labels so far, the fit's mean squared error,
    and the episodes, steps and falls of the rollouts whose labels it added."""
    config: CloneConfig

    def record(self) -> dict[str, Any]:
        """What a run folder keeps of it (clone.json)."""
        return {"config": asdict(self.config), "rounds": self.rounds}


def clone_stepping(
    env: gym.Env,
    hidden: tuple[int, ...],
    seed: int = 0,
    config: CloneConfig = CloneConfig(),
    progress: bool | None = None,
) -> Clone:
    """Clone the stepping controller of `env` (a legged environment in the position action
    mode, with tuned stepping gains) into an actor of hidden widths `hidden`, by DAgger from
    starts seed + SEED_OFFSET + k; a progress bar on stderr with `progress` (None: where
    stderr is a terminal)."""
    teacher = SteppingPolicy(env)
    generator = torch.Generator().manual_seed(seed)
    rng = np.random.default_rng(seed + SEED_OFFSET)
    first = seed + SEED_OFFSET
    obs, labels, rollouts = _collect(env, teacher, None, 1.0, config.teacher_episodes, first, rng)
    actor = _Standardised(obs, hidden, labels.shape[1], generator)
    rounds = [_round(obs, actor.fit(obs, labels, config, config.epochs, generator), rollouts)]
    bar = tqdm(
        total=config.rounds, desc="cloning the stepping controller", disable=_hidden(progress)
    )
    first += config.teacher_episodes
    for i in range(1, config.rounds + 1):
        beta = config.mixing**i
        new_obs, new_labels, rollouts = _collect(
            env, teacher, actor, beta, config.episodes, first, rng
        )
        first += config.episodes
        obs, labels = np.concatenate((obs, new_obs)), np.concatenate((labels, new_labels))
        mse = actor.fit(obs, labels, config, config.refit_epochs, generator)
        rounds.append(_round(obs, mse, rollouts))
        bar.set_postfix(falls=f"{rollouts['falls']}/{config.episodes}", mse=f"{mse:.1e}")
        bar.update()
    bar.close()
    return Clone(actor.folded(), rounds, config)


def _hidden(progress: bool | None) -> bool | None:
    """tqdm's `disable` for `progress` (its None: hidden unless stderr is a terminal)."""
    return None if progress is None else not progress


def _round(obs: NDArray, mse: float, rollouts: dict[str, int]) -> dict[str, float]:
    return {"labels": len(obs), "mse": mse, **rollouts}


def _collect(
    env: gym.Env,
    teacher: SteppingPolicy,
    actor: _Standardised | None,
    beta: float,
    episodes: int,
    first: int,
    rng: np.random.Generator,
) -> tuple[NDArray[np.float32], NDArray[np.float32], dict[str, int]]:
    """Episodes from starts first, first + 1, ...: each step's observation and the teacher's
    action there (its state machine advanced), the teacher's action executed with probability
    `beta`, the actor's otherwise."""
    observations, labels = [], []
    steps = falls = 0
    for k in range(episodes):
        obs, _ = env.reset(seed=first + k)
        done = False
        while not done:
            label = teacher(obs)
            observations.append(obs)
            labels.append(label)
            executed = label if actor is None or rng.random() < beta else actor.act(obs)
            obs, _, terminated, truncated, _ = env.step(executed)
            done = terminated or truncated
            steps += 1
            falls += bool(terminated)
    rollouts = {"episodes": episodes, "steps": steps, "falls": falls}
    return np.array(observations), np.array(labels), rollouts


class _Standardised:
    """An `MLP` actor on standardised observations, (obs - mean) / std, the statistics of the
    first labels."""

    def __init__(
        self, obs: NDArray, hidden: tuple[int, ...], n_out: int, generator: torch.Generator
    ) -> None:
        self.mean = torch.as_tensor(obs.mean(0), dtype=torch.float32)
        # observations that do not vary (a flag that never changed) keep their scale
        self.std = torch.as_tensor(np.maximum(obs.std(0), 1e-3), dtype=torch.float32)
        self.net = MLP(obs.shape[1], hidden, n_out, generator, tanh=True)

    def act(self, obs: NDArray) -> NDArray[np.float32]:
        with torch.no_grad():
            return self.net(self._input(torch.as_tensor(obs, dtype=torch.float32))).numpy()

    def _input(self, obs: Tensor) -> Tensor:
        return (obs - self.mean) / self.std

    def fit(
        self,
        obs: NDArray,
        labels: NDArray,
        config: CloneConfig,
        epochs: int,
        generator: torch.Generator,
    ) -> float:
        """Adam on the mean squared error over `epochs` passes; returns the error after."""
        net = self.net
        optimiser = torch.optim.Adam(net.parameters(), config.lr)
        batches = -(-len(obs) // config.batch_size)
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, epochs * batches)
        x = self._input(torch.as_tensor(obs, dtype=torch.float32))
        y = torch.as_tensor(labels, dtype=torch.float32)
        for _ in range(epochs):
            order = torch.randperm(len(x), generator=generator)
            for rows in order.split(config.batch_size):
                loss = (net(x[rows]) - y[rows]).square().mean()
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
                schedule.step()
        with torch.no_grad():
            return float((net(x) - y).square().mean())

    def folded(self) -> dict[str, Tensor]:
        """The state dict of the same actor on raw observations: the standardisation folded
        into the first layer, W' = W / std, b' = b - W' mean."""
        state = {name: value.detach().clone() for name, value in self.net.state_dict().items()}
        weight = state["layers.0.weight"] / self.std
        state["layers.0.weight"] = weight
        state["layers.0.bias"] = state["layers.0.bias"] - weight @ self.mean
        return state
