"""Stable-Baselines3's TD3 and SAC and sb3-contrib's CrossQ as runs: what a user would pick
instead of guidewalk's learner.

Each trains on the run's environment, reward and budget without a parent or mirrored
transitions, with its library's own defaults but for the network sizes, which are the
configuration's hidden layers (64-64 by default: SAC's 256-256 and CrossQ's 256-256 actor and
1024-1024 critics, 2048-2048 in its paper, do not fit a 2-core CPU). TD3 has, as before, a
user's settings for the task on top: Gaussian exploration noise 0.1, batch 256,
learning_starts 1000. What differs between the algorithms is a row of `ALGORITHMS`; the rest
is one code path, `train_sb3`. Every `eval_every` steps the policy is evaluated unassisted as
guidewalk's trainer evaluates (`eval_episodes` perturbed starts, the same start seeds, through
the library's `predict`, deterministic, which puts CrossQ's batch normalisation in eval mode),
and its best policy chosen by the trainer's rule (`selection_rank`, then the final selection
of `Candidates`). The run folder is guidewalk's (`RunDir`: config.json, whose "learner" says
which algorithm trained, e.g. "sb3-td3", "sb3-sac", "sb3-crossq"; provenance.json, with the
library's version; progress.csv; selection.json) with the library's own policy files,
policy.zip and best_policy.zip, so that `guidewalk evaluate` and `view` and the experiment's
table read it as any run. These runs do not resume: a checkpoint would need the replay buffer.
"""

from __future__ import annotations

import importlib
import importlib.util
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rl.learning.config import TrainConfig, env_description, make_env
from rl.learning.ddpg import DDPGConfig
from rl.learning.evaluation import (
    Candidates,
    evaluate_policy,
    make_evaluation_env,
    progress_columns,
    selection_rank,
    summarise,
)
from rl.learning.run_dir import RunDir

__all__ = [
    "ALGORITHMS",
    "SB3Algorithm",
    "algorithm_of",
    "sb3_config",
    "train_sb3",
]


@dataclass(frozen=True)
class SB3Algorithm:
    """What one Stable-Baselines3 (or sb3-contrib) algorithm brings to `train_sb3`."""

    learner: str
    """What the run's config.json says as "learner" (`RunDir.learner`)."""
    title: str
    """Its name in messages."""
    module: str
    """The module that holds the algorithm's class."""
    name: str
    """The algorithm's class in `module`."""
    package: str
    """The pip package that brings `module`."""
    settings: Mapping[str, Any]
    """Its settings in guidewalk's terms (`DDPGConfig`'s fields, as far as they have them),
    which config.json records: the library's defaults, but where `passed` says otherwise."""
    passed: tuple[str, ...] = ()
    """Fields of `settings` given to the algorithm (under the same name) instead of its
    defaults."""
    action_noise: bool = False
    """Gaussian exploration noise of `settings`' gaussian_sigma (TD3's deterministic policy);
    without it the algorithm explores with its own stochastic policy."""

    def installed(self) -> bool:
        """Whether `module` can be imported."""
        return importlib.util.find_spec(self.module.partition(".")[0]) is not None

    def require(self) -> None:
        """ValueError, in one line naming the pip package, when `module` is missing."""
        if not self.installed():
            raise ValueError(f"{self.title} needs {self.package}: pip install {self.package}")

    def load_class(self) -> type:
        """The algorithm's class (`require` first)."""
        self.require()
        return getattr(importlib.import_module(self.module), self.name)

    def version(self) -> str | None:
        """The installed version of `package`, None when it is missing."""
        try:
            return metadata.version(self.package)
        except metadata.PackageNotFoundError:
            return None


ALGORITHMS: dict[str, SB3Algorithm] = {
    "td3": SB3Algorithm(
        learner=RunDir.SB3_LEARNER,
        title="Stable-Baselines3's TD3",
        module="stable_baselines3",
        name="TD3",
        package="stable-baselines3",
        # SB3 TD3's defaults (twin critics, target noise 0.2, policy delay 2, lr 1e-3, PyTorch's
        # fan-in init) and a user's settings for the task: Gaussian noise 0.1, learning_starts
        # 1000, batch 256
        settings={
            "twin_critics": True,
            "target_policy_noise": 0.2,
            "policy_delay": 2,
            "final_init": None,
            "learning_starts": 1000,
            "batch_size": 256,
            "noise": "gaussian",
            "gaussian_sigma": 0.1,
        },
        passed=("learning_starts", "batch_size"),
        action_noise=True,
    ),
    "sac": SB3Algorithm(
        learner="sb3-sac",
        title="Stable-Baselines3's SAC",
        module="stable_baselines3",
        name="SAC",
        package="stable-baselines3",
        # SB3 SAC's defaults: lr 3e-4, batch 256, learning_starts 100, tau 0.005, twin critics,
        # targets updated every step, no action noise (a squashed Gaussian policy, entropy
        # coefficient learned towards -dim(action))
        settings={
            "twin_critics": True,
            "final_init": None,
            "actor_lr": 3e-4,
            "critic_lr": 3e-4,
            "learning_starts": 100,
            "batch_size": 256,
            "tau": 0.005,
            "gaussian_sigma": 0.0,
        },
    ),
    "crossq": SB3Algorithm(
        learner="sb3-crossq",
        title="sb3-contrib's CrossQ",
        module="sb3_contrib",
        name="CrossQ",
        package="sb3-contrib",
        # sb3-contrib CrossQ's defaults: SAC without target networks (tau 1), batch
        # renormalisation in actor and critics, lr 1e-3 (Adam betas 0.5, 0.999), policy delay
        # 3, batch 256, learning_starts 100, no action noise
        settings={
            "twin_critics": True,
            "final_init": None,
            "actor_lr": 1e-3,
            "critic_lr": 1e-3,
            "learning_starts": 100,
            "batch_size": 256,
            "tau": 1.0,
            "policy_delay": 3,
            "gaussian_sigma": 0.0,
        },
    ),
}
"""The algorithms `train_sb3` trains, by the name it takes."""


def algorithm_of(learner: str | None) -> SB3Algorithm | None:
    """The algorithm whose runs say `learner` in config.json; None for guidewalk's own."""
    return next((a for a in ALGORITHMS.values() if a.learner == learner), None)


def _algorithm(name: str) -> SB3Algorithm:
    if name not in ALGORITHMS:
        raise ValueError(f"unknown SB3 algorithm {name!r}; choose from {', '.join(ALGORITHMS)}")
    return ALGORITHMS[name]


def sb3_config(config: TrainConfig, algorithm: str = "td3") -> TrainConfig:
    """`config` as `algorithm` (a key of `ALGORITHMS`) trains it, and as its run's config.json
    records it: no parent, no mirrored transitions, no mirror loss, the algorithm's settings
    in guidewalk's terms, and the configuration's hidden layers and torch threads."""
    learner = DDPGConfig(
        **_algorithm(algorithm).settings,
        hidden=config.ddpg.hidden,
        torch_threads=config.ddpg.torch_threads,
    )
    return replace(config, parent="none", mirror=False, ddpg=learner)


def train_sb3(
    config: TrainConfig, out: str | Path, algorithm: str = "td3", overwrite: bool = False
) -> dict[str, Any]:
    """Train `algorithm` (a key of `ALGORITHMS`) for `config.steps` on `config`'s environment,
    at `sb3_config`'s settings, into the run folder `out`.

    Returns
    -------
    dict
        The last evaluation's progress row.

    Raises
    ------
    ValueError
        When the algorithm's package is missing (before the folder is made).
    """
    spec = _algorithm(algorithm)
    Algorithm = spec.load_class()
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.noise import NormalActionNoise

    from controllers.parent import body_properties

    config = sb3_config(config, algorithm).resolved()
    learner = config.ddpg
    run = RunDir.create(out, overwrite)
    run.write_config({**config.to_dict(), "learner": spec.learner})
    run.record_session(0, learner_library={spec.package: spec.version()})
    torch.set_num_threads(learner.torch_threads)
    env = make_env(config)
    act_dim = env.action_space.shape[0]
    options: dict[str, Any] = {name: getattr(learner, name) for name in spec.passed}
    if spec.action_noise:
        sigma = learner.gaussian_sigma * np.ones(act_dim)
        options["action_noise"] = NormalActionNoise(np.zeros(act_dim), sigma)
    model = Algorithm(
        "MlpPolicy",
        env,
        **options,
        policy_kwargs={"net_arch": list(learner.hidden)},
        seed=config.seed,
        device="cpu",
        verbose=0,
    )
    model.set_logger(Logger(folder=None, output_formats=[]))
    evaluation_env = make_evaluation_env(config)
    mass = body_properties(config.robot, env_description(evaluation_env)).mass
    band = config.profile().gait_band
    duration = evaluation_env.unwrapped.episode_duration

    class Evaluate(BaseCallback):
        """The trainer's iteration end: a multi-start evaluation, a progress row, the best."""

        def _on_training_start(self) -> None:
            self.best: tuple[float, ...] = (-np.inf,)
            self.candidates = Candidates(config.select_top)
            self.start = self.last_time = time.perf_counter()
            self.row: dict[str, Any] = {}

        def _on_step(self) -> bool:
            if self.num_timesteps % config.eval_every == 0:
                self._evaluate()
            return True

        def _evaluate(self) -> None:
            evaluation = evaluate(config.eval_episodes, config.seed + 10_000)
            rank = selection_rank(evaluation)
            if rank > self.best:
                self.best = rank
                model.save(run / RunDir.SB3_BEST_POLICY)
            self.candidates.offer(rank, self.num_timesteps, snapshot)
            now = time.perf_counter()
            episodes = [info["r"] for info in model.ep_info_buffer]
            self.row = {
                "step": self.num_timesteps,
                **progress_columns(evaluation),
                "assistance": 0.0,
                "x": "0 0",
                "train_return": float(np.mean(episodes)) if episodes else float("nan"),
                "episodes": model._episode_num,
                "steps_per_s": config.eval_every / (now - self.last_time),
                "wall_time": now - self.start,
            }
            self.last_time = now
            run.append_progress(self.row)

    def evaluate(episodes: int, seed: int) -> dict[str, Any]:
        rollouts = evaluate_policy(evaluation_env, _act(model), episodes, seed=seed)
        return summarise(rollouts, mass, band, duration)

    def snapshot() -> dict[str, torch.Tensor]:
        """The policy's parameters and buffers (CrossQ's batch statistics too)."""
        return {k: v.detach().clone() for k, v in model.policy.state_dict().items()}

    def again(parameters: dict[str, torch.Tensor]) -> dict[str, Any]:
        model.policy.load_state_dict(parameters)
        return evaluate(config.select_starts, config.seed + 20_000)

    callback = Evaluate()
    try:
        model.learn(config.steps, callback=callback)
        model.save(run / RunDir.SB3_POLICY)
        selected = callback.candidates.select(again)  # the trainer's final selection
        if selected is not None:
            model.policy.load_state_dict(selected[0])
            model.save(run / RunDir.SB3_BEST_POLICY)
            run.write_selection(selected[1])
    finally:
        env.close()
        evaluation_env.close()
    return callback.row


def _act(model: Any) -> Callable[[np.ndarray], np.ndarray]:
    """The library's deterministic `predict`, which also sets the policy's eval mode."""
    return lambda obs: model.predict(obs, deterministic=True)[0]
