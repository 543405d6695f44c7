"""Stable-Baselines3's TD3 as a run: what a user would pick instead of guidewalk's learner.

It trains on the run's environment, reward and budget without a parent or mirrored
transitions, at the sizes a user would pick for the task: the configuration's hidden layers,
Gaussian noise 0.1, batch 256, learning_starts 1000, SB3's other defaults (`sb3_config`).
Every `eval_every` steps it is evaluated unassisted as guidewalk's trainer evaluates
(`eval_episodes` perturbed starts, the same start seeds), and its best policy chosen by the
trainer's rule (`selection_rank`, then the final selection of `Candidates`). The run folder
is guidewalk's (`RunDir`: config.json, saying "learner": "sb3-td3", provenance.json,
progress.csv, selection.json) with SB3's own policy files, policy.zip and best_policy.zip, so
that `guidewalk evaluate` and `view` and the experiment's table read it as any run. SB3's runs
do not resume: a checkpoint would need its replay buffer.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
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

__all__ = ["sb3_config", "train_sb3_td3"]


def sb3_config(config: TrainConfig) -> TrainConfig:
    """`config` as SB3's TD3 trains it, and as its run's config.json records it: no parent, no
    mirrored transitions, and SB3 TD3's defaults in guidewalk's terms (twin critics, target
    noise 0.2, policy delay 2, learning_starts 1000, batch 256, fan-in init, no mirror loss)
    with Gaussian exploration noise of 0.1 and the configuration's hidden layers."""
    learner = DDPGConfig.td3(
        hidden=config.ddpg.hidden,
        final_init=None,
        learning_starts=1000,
        batch_size=256,
        noise="gaussian",
        gaussian_sigma=0.1,
        torch_threads=config.ddpg.torch_threads,
    )
    return replace(config, parent="none", mirror=False, ddpg=learner)


def train_sb3_td3(config: TrainConfig, out: str | Path, overwrite: bool = False) -> dict[str, Any]:
    """Train SB3's TD3 (`sb3_config`) for `config.steps` on `config`'s environment, into the
    run folder `out`; returns the last evaluation's progress row."""
    try:
        from stable_baselines3 import TD3
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.logger import Logger
        from stable_baselines3.common.noise import NormalActionNoise
    except ImportError:
        raise ValueError("SB3's TD3 needs stable-baselines3 (the dev extra)") from None
    from controllers.parent import body_properties

    config = sb3_config(config).resolved()
    learner = config.ddpg
    run = RunDir.create(out, overwrite)
    run.write_config({**config.to_dict(), "learner": RunDir.SB3_LEARNER})
    run.record_session(0)
    torch.set_num_threads(learner.torch_threads)
    env = make_env(config)
    act_dim = env.action_space.shape[0]
    sigma = learner.gaussian_sigma * np.ones(act_dim)
    model = TD3(
        "MlpPolicy",
        env,
        learning_starts=learner.learning_starts,
        batch_size=learner.batch_size,
        action_noise=NormalActionNoise(np.zeros(act_dim), sigma),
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
    return lambda obs: model.predict(obs, deterministic=True)[0]
