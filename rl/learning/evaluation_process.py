"""A run's unassisted evaluations in a process of their own, beside its training.

After each iteration a trainer evaluates its policy from `eval_episodes` starts: with a walking
3D policy that is as many environment steps again as the iteration trained with, a tenth to a
seventh of a lone seed's time (`guidewalk bench trainer --init infant/g+or`). Nothing in
training waits for the result (the schedule and the curriculum's trials use the training
returns and trials of their own), so a core the training leaves free can take them:
`EvaluationProcess` runs them there, the trainer records each one when it is in, in order
(`rl.learning.trainer`), and the run's files are those of evaluations in the training process,
bit for bit (tests/test_trainer.py checks it). The process builds its environment as the
trainer does and sets torch's threads and denormal flushing as the learner does, so that its
arithmetic is the same. It is started by "spawn", not forked from a process that holds
torch's and MuJoCo's state: a script that trains with it needs Python's `if __name__ ==
"__main__":` guard.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

import torch
from torch import Tensor

from rl.learning.config import TrainConfig
from rl.learning.evaluation import body_mass, evaluation_summary, make_evaluation_env
from rl.learning.policy import Networks, Policy

__all__ = ["EvaluationProcess"]

_judge: _Judge | None = None
"""The evaluation process's environment and figures (set by its initializer)."""


class EvaluationProcess:
    """One process evaluating the policies of the run of `config` (as its training process's
    `Trainer.evaluate(None)` would); `close` ends it."""

    def __init__(self, config: TrainConfig) -> None:
        self._pool = ProcessPoolExecutor(
            max_workers=1,
            mp_context=multiprocessing.get_context("spawn"),  # no forked torch or MuJoCo state
            initializer=_start,
            initargs=(config.to_dict(),),
        )

    def submit(self, actor: dict[str, Tensor], episodes: int, seed: int) -> Future:
        """The summary (`evaluation_summary`) of the actor of state dict `actor` from starts
        seed, seed + 1, ..., when done."""
        return self._pool.submit(_evaluate, actor, episodes, seed)

    def close(self) -> None:
        self._pool.shutdown(cancel_futures=True)


class _Judge:
    """What the evaluation process keeps between evaluations."""

    def __init__(self, config: dict[str, Any]) -> None:
        self.config = c = TrainConfig.from_dict(config).resolved()
        if c.ddpg.torch_threads is not None:
            torch.set_num_threads(c.ddpg.torch_threads)
        if c.ddpg.flush_denormal is not None:
            torch.set_flush_denormal(c.ddpg.flush_denormal)
        self.env = make_evaluation_env(c)
        self.mass = body_mass(c.robot, self.env)

    def evaluate(self, actor: dict[str, Tensor], episodes: int, seed: int) -> dict[str, Any]:
        space = self.env.observation_space.shape[0], self.env.action_space.shape[0]
        networks = Networks(*space, self.config.ddpg.hidden, actor, None)
        policy = Policy.of(networks)
        act = lambda obs: policy.predict(obs)[0]  # noqa: E731
        return evaluation_summary(self.config, self.env, act, episodes, seed, self.mass)


def _start(config: dict[str, Any]) -> None:
    global _judge
    _judge = _Judge(config)


def _evaluate(actor: dict[str, Tensor], episodes: int, seed: int) -> dict[str, Any]:
    assert _judge is not None, "the evaluation process starts with _start"
    return _judge.evaluate(actor, episodes, seed)
