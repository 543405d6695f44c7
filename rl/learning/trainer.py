"""The trainer: environment + reward + parent system + assistance schedule + DDPG.

Training runs in iterations of `eval_every` environment steps. After each one the policy is
evaluated deterministically with no assistance (that is the learning curve), and the schedule
decides the next assistance vector x = (balance, propulsion) from the iteration's returns and, for
the curriculum, from trial rollouts at lower x. Checkpoints hold the whole training state as
tensors and plain data (`rl.learning.run_dir`): the agent with its generators and its replay
buffer (each checkpoint writes the transitions added since the last, `rl.learning.replay_log`),
the schedule, the training environment mid-episode (MuJoCo's own state, `WalkerEnv.
episode_state`), counters; so `resume` continues exactly where it stopped: with the same seed, a
resumed run's learning curve equals an uninterrupted one on CPU. Nothing in training waits
for an evaluation's result, so `eval_process` (`guidewalk train --eval-process`) has them
computed in a process of their own (`rl.learning.evaluation_process`) and records each when it
is in: the same files, and a lone seed's run about a tenth faster.

`run_batch` trains several runs together, one seed each (`train_seeds`, `guidewalk train
--seeds`): their agents form one `DDPGBatch`, their environments are stepped in turn, and each
run evaluates, withdraws its own help, writes its own folder and checkpoints as it would alone.
A single run is a batch of one.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import re
import time
import warnings
from collections import deque
from collections.abc import Sequence
from concurrent.futures import Future, ProcessPoolExecutor, wait
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from tqdm import tqdm

from controllers.parent import ParentSystem, body_properties, tune_parent
from controllers.schedules import Schedule, make_schedule
from controllers.stepping import gains_path
from rl.learning.cloning import clone_stepping
from rl.learning.config import TEACHER, TrainConfig, env_description, make_env
from rl.learning.ddpg import DDPG, DDPGBatch
from rl.learning.evaluation import (
    Candidates,
    Policy,
    body_mass,
    episode_return,
    evaluation_summary,
    make_evaluation_env,
    progress_columns,
    selection_rank,
)
from rl.learning.evaluation_process import EvaluationProcess
from rl.learning.fine_tuning import InitMismatchError, find_init, set_actor, start_from
from rl.learning.guide import SteppingGuide, guide_share
from rl.learning.provenance import MixedRunWarning
from rl.learning.replay_log import ReplayLog
from rl.learning.run_dir import CheckpointError, RunDir
from rl.learning.timings import Timings
from toolbox.errors import GuidewalkError

__all__ = [
    "SeedListError",
    "Trainer",
    "parent_system",
    "parse_seeds",
    "run_batch",
    "train",
    "train_seeds",
]


class Trainer:
    """Holds a run's state; `run()` trains to `config.steps`, checkpointing on the way.

    `config` is resolved against the robot's profile (`TrainConfig.resolved`) and written so to
    the run folder's config.json. `out` must not hold another run unless `overwrite`
    (`RunDir.create`), which is made once the run is built, so that a run that cannot be
    built leaves no folder; `resume` continues the run a folder holds. A new (`fresh`) run's
    learner starts from `config.init` if given (`rl.learning.fine_tuning`); a resumed one's
    comes from its checkpoint."""

    def __init__(
        self,
        config: TrainConfig,
        out: str | Path | RunDir,
        overwrite: bool = False,
        fresh: bool = True,
    ) -> None:
        if not isinstance(out, RunDir):
            RunDir.refuse_runs([out], overwrite)
        self.config = c = config.resolved()
        self.eval_env = make_evaluation_env(c)
        self.mass = body_mass(c.robot, self.eval_env)
        self.parent = parent_system(c, self.eval_env) if c.parent == "tuned" else None
        self.env = make_env(c, self.parent)
        self.guide = (
            SteppingGuide(self.env, imitation=c.imitation) if c.parent == "stepping" else None
        )
        """The stepping controller guiding the training (its actions or its reward), if any."""
        maps = self.env.unwrapped.mirror() if c.mirror or c.ddpg.mirror_loss else None
        spaces = (self.env.observation_space, self.env.action_space)
        self.agent = DDPG(spaces, c.ddpg, c.seed, mirror=maps)
        self._clone: dict[str, Any] | None = None
        """How the stepping controller was cloned, for a new run that starts from it."""
        if fresh and c.init is not None:
            self.config = c = (
                self._clone_teacher() if c.init == TEACHER else self._start_from(c.init)
            )
        self.mirror = maps if c.mirror else None
        self.schedule = self._make_schedule()
        self._apply(self.schedule.x)
        self.run_dir = out if isinstance(out, RunDir) else RunDir.create(out, overwrite)
        self.out = self.run_dir.path
        if self._clone is not None:
            (self.run_dir / RunDir.CLONE).write_text(json.dumps(self._clone, indent=2) + "\n")
        self.replay = ReplayLog(self.run_dir / RunDir.REPLAY)
        """The replay buffer's transitions as the last checkpoint wrote them."""
        self.step = 0
        self.episodes = 0
        self.wall_time = 0.0
        self.best: tuple[float, ...] = (-np.inf,)
        """(success rate, band criteria met, median distance) of the best policy so far."""
        self.candidates = Candidates(c.select_top)
        """The best iterations' policies (agent states) for the final selection."""
        self.buffer_emptied = False
        """Whether the replay buffer was emptied when the help reached 0 (`TrainConfig.refill`)."""
        self.obs, _ = self.env.reset(seed=c.seed)
        self.episode_return = 0.0
        self.iteration_returns: list[float] = []
        self.timings = Timings()
        """Where the run's time goes; `run_batch` gives the runs of a batch one to share."""
        self.evaluator: EvaluationProcess | None = None
        """The process evaluating the iterations' policies, or None to evaluate them here
        (`run_batch`'s `eval_process`)."""
        self._evaluations: deque[
            tuple[int, dict[str, Any] | Future, dict[str, Any], dict[str, Any] | None]
        ] = deque()
        """The iterations whose evaluations are not yet recorded: (step, the evaluation or its
        future, the rest of the progress row, the agent's state then or None for now)."""
        self._writer = None

    # -- construction ------------------------------------------------------------------------

    def _make_schedule(self) -> Schedule:
        """The configured schedule from x0; with no parent, a constant zero."""
        c = self.config
        if c.parent == "none":
            return make_schedule("constant", np.zeros(2))
        params = dict(c.schedule_params)
        if c.schedule == "linear":
            params.setdefault("decay_steps", max(1, int(c.withdraw_steps)))
        elif c.schedule == "exponential":
            params.setdefault("half_life", c.withdraw_steps / np.log2(100.0))
        return make_schedule(c.schedule, np.array(c.x0, dtype=float), **params)

    def _start_from(self, init: str) -> TrainConfig:
        """Set the agent's networks to those of the policy `init` names; returns the
        configuration that records it (its file's path or shipped name, and SHA-256)."""
        c = self.config
        source = find_init(init)
        if c.init_sha256 is not None and source.sha256 != c.init_sha256:
            raise InitMismatchError(
                f"--init {init} has changed since the run this configuration is of recorded it "
                f"(SHA-256 {c.init_sha256[:12]}..., now {source.sha256[:12]}...)"
            )
        start_from(self.agent, source, c.robot)
        return replace(c, init=source.name, init_sha256=source.sha256)

    def _clone_teacher(self) -> TrainConfig:
        """Set the agent's actor to the stepping controller's clone (`rl.learning.cloning`);
        returns the configuration that records the gains' SHA-256."""
        c = self.config
        digest = hashlib.sha256(gains_path(c.robot).read_bytes()).hexdigest()
        if c.init_sha256 is not None and digest != c.init_sha256:
            raise InitMismatchError(
                f"--init {TEACHER}: {c.robot}'s stepping gains have changed since the run this "
                f"configuration is of recorded them (SHA-256 {c.init_sha256[:12]}..., now "
                f"{digest[:12]}...)"
            )
        env = make_env(c)
        try:
            clone = clone_stepping(env, c.ddpg.hidden, c.seed)
        finally:
            env.close()
        set_actor(self.agent, clone.actor)
        self._clone = clone.record()
        return replace(c, init_sha256=digest)

    def _apply(self, x: np.ndarray) -> None:
        if self.parent is not None:
            self.parent.strength = x
        if self.guide is not None:
            self.guide.share = guide_share(x, self.config.x0)

    # -- training ----------------------------------------------------------------------------

    def run(self, progress: bool = True, eval_process: bool = False) -> dict[str, Any]:
        """Train to `config.steps`; returns the last evaluation (`run_batch` of this run)."""
        return run_batch([self], progress, eval_process=eval_process)[0]

    def advance(self, action: np.ndarray) -> bool:
        """Step the environment with `action` and store the transition (and its mirror image);
        returns whether the agent may update now, which it may not while refilling (the
        `rl.learning.ddpg.Stepper` of `DDPGBatch.run`)."""
        with self.timings.part("env"):  # the guide's controller counts as the environment's
            bonus = 0.0
            if self.guide is not None:  # the executed, guided action is the one stored
                action, bonus = self.guide.guide(self.obs, action)
            next_obs, reward, terminated, truncated, _ = self.env.step(action)
            reward = float(reward) + bonus
        with self.timings.part("update"):
            # refilling: updates resume at `refill` transitions
            refilling = self.buffer_emptied and self.agent.buffer.size + 1 < self.config.refill
            self.agent.store(
                self.obs, action, float(reward), next_obs, terminated, truncated, self.mirror
            )
        self.episode_return += float(reward)
        self.step += 1
        if terminated or truncated:
            self.iteration_returns.append(self.episode_return)
            self.episodes += 1
            self.episode_return = 0.0
            with self.timings.part("env"):
                self.obs, _ = self.env.reset()
        else:
            self.obs = next_obs
        return not refilling

    def _end_iteration(self, steps_per_s: float) -> None:
        """Evaluate the policy (or have `evaluator` do so), let the schedule decide the next
        help, and queue the evaluation with the rest of the iteration's progress row for
        `record_evaluations`."""
        c = self.config
        with self.timings.part("evaluation"):
            if self.evaluator is None:
                evaluation: dict[str, Any] | Future = self.evaluate(assistance=None)
                state = None
            else:  # the policy as it is now, for the best policy's file and the candidates
                state = self.agent.state_dict(include_buffer=False)
                evaluation = self.evaluator.submit(state["actor"], c.eval_episodes, c.seed + 10_000)
        train_return = (
            float(np.mean(self.iteration_returns))
            if self.iteration_returns
            else self.episode_return
        )
        self.iteration_returns = []
        warming_up = c.schedule == "curriculum" and self.step < c.warmup_steps
        if not warming_up:
            self._apply(
                self.schedule.update(self.step, evaluate=self._trial, average_return=train_return)
            )
        x = self.schedule.x
        if c.refill and c.parent != "none" and not x.any() and not self.buffer_emptied:
            # The helped transitions' next states carry the parent's forces: an off-policy
            # critic replaying them goes on predicting help that is gone (the guide's keep
            # the buffer unless asked: `TrainConfig._refill`).
            self.agent.buffer.clear()
            self.buffer_emptied = True
        row = {
            "assistance": float(np.linalg.norm(x)),
            "x": " ".join(f"{v:.6g}" for v in x),
            "train_return": train_return,
            "episodes": self.episodes,
            "steps_per_s": steps_per_s,
            "wall_time": self.wall_time,
        }
        if self.guide is not None:
            row["guide_share"] = self.guide.share
        self.run_dir.write_schedule_log(record.to_dict() for record in self.schedule.log)
        self._evaluations.append((self.step, evaluation, row, state))

    def record_evaluations(self, wait: bool) -> dict[str, Any] | None:
        """Record the iterations' evaluations that are in, in order (all of them, waiting for
        each, if `wait`): each one's progress row, the best policy's file, the candidates.
        Returns the last row recorded, None if none was."""
        row = None
        while self._evaluations:
            step, evaluation, rest, state = self._evaluations[0]
            if isinstance(evaluation, Future):
                if not (wait or evaluation.done()):
                    break
                with self.timings.part("evaluation"):
                    evaluation = evaluation.result()
            self._evaluations.popleft()
            row = self._record_evaluation(step, evaluation, rest, state)
        return row

    def _record_evaluation(
        self,
        step: int,
        evaluation: dict[str, Any],
        rest: dict[str, Any],
        state: dict[str, Any] | None,
    ) -> dict[str, Any]:
        """The progress row of the iteration ending at `step`, of its evaluation and the rest
        of its columns, written; the policy (the agent now, or as it was then: `state`) kept
        as the best and as a candidate if it is among them."""
        row = {"step": step, **progress_columns(evaluation), **rest}
        rank = selection_rank(evaluation)
        if rank > self.best:
            self.best = rank
            path = self.run_dir.policy_path(best=True)
            if state is None:
                self.agent.save(path)
            else:
                self.agent.save_state(path, state)
        now = lambda: self.agent.state_dict(include_buffer=False)  # noqa: E731
        self.candidates.offer(rank, step, now if state is None else lambda: state)
        self.run_dir.append_progress(row)
        self._log_scalars(row)
        return row

    def select_best(self) -> None:
        """The final selection (`TrainConfig.select_top`): each candidate evaluated unassisted
        from `select_starts` starts of their own; the best saved as best_policy.pt, and the
        evaluations as selection.json."""
        c = self.config
        selected = self.candidates.select(
            lambda state: self.evaluate(None, c.select_starts, self._agent(state), c.seed + 20_000)
        )
        if selected is not None:
            self._agent(selected[0]).save(self.run_dir.policy_path(best=True))
            self.run_dir.write_selection(selected[1])

    def _agent(self, state: dict[str, Any]) -> DDPG:
        """An agent of this run's learner in `state` (a candidate's)."""
        spaces = (self.env.observation_space, self.env.action_space)
        agent = DDPG(spaces, self.config.ddpg, self.config.seed)
        agent.load_state_dict(state)
        return agent

    def evaluate(
        self,
        assistance: np.ndarray | None,
        episodes: int | None = None,
        agent: DDPG | None = None,
        seed: int | None = None,
    ) -> dict:
        """Deterministic rollouts of the agent (by default the one training) on the evaluation
        environment, unassisted unless `assistance` (an x) is given, from the iterations'
        starts unless `seed` gives others."""
        c = self.config
        return evaluation_summary(
            c,
            self.eval_env,
            self._evaluation_policy(assistance, agent or self.agent),
            episodes or c.eval_episodes,
            c.seed + 10_000 if seed is None else seed,
            self.mass,
        )

    def _evaluation_policy(self, assistance: np.ndarray | None, agent: DDPG) -> Policy:
        """`agent`'s deterministic policy on the evaluation environment, which this sets to
        the help at `assistance` (an x), or none."""
        env = self.eval_env.unwrapped
        if assistance is not None and self.parent is not None:
            helper = copy.deepcopy(self.parent)  # its own state, beside the training env's
            helper.strength = assistance
            env.set_assistance(helper)
        else:
            env.set_assistance(None)
        if assistance is None or self.guide is None or self.config.imitation:
            return lambda obs: agent.predict(obs)[0]  # an imitation term helps no trial
        guide = SteppingGuide(self.eval_env, guide_share(assistance, self.config.x0))
        return lambda obs: guide.guide(obs, agent.predict(obs)[0])[0]

    def _trial(self, x: np.ndarray) -> float:
        """The curriculum's evaluate(x): the median return of `trial_episodes` rollouts at
        assistance x, from the iterations' evaluation starts (returns alone: a trial needs
        none of the gait's figures)."""
        c = self.config
        with self.timings.part("evaluation"):
            policy = self._evaluation_policy(x, self.agent)
            seeds = range(c.seed + 10_000, c.seed + 10_000 + c.trial_episodes)
            return float(np.median([episode_return(self.eval_env, policy, s) for s in seeds]))

    # -- files -------------------------------------------------------------------------------

    def _log_scalars(self, row: dict[str, Any]) -> None:
        if self._writer is None:
            from torch.utils.tensorboard import SummaryWriter

            self._writer = SummaryWriter(str(self.run_dir / RunDir.TENSORBOARD))
        for key in ("eval_return", "eval_distance", "assistance", "train_return", "steps_per_s"):
            self._writer.add_scalar(key, row[key], row["step"])
        self._writer.flush()

    def save_checkpoint(self) -> Path:
        """Everything the next steps depend on, as tensors and plain data (`RunDir`); of the
        replay buffer, the transitions added since the last checkpoint (`ReplayLog`)."""
        replay = self.replay.append(self.agent.buffer)
        path = self.run_dir.write_checkpoint(
            {
                "config": self.config.to_dict(),
                "agent": self.agent.state_dict(include_buffer=False),
                "replay": replay,
                "schedule": self.schedule.state_dict(),
                "env": self.env.unwrapped.episode_state(),
                "guide": None if self.guide is None else self.guide.state_dict(),
                "obs": torch.from_numpy(np.asarray(self.obs).copy()),
                "counters": {
                    "step": self.step,
                    "episodes": self.episodes,
                    "wall_time": self.wall_time,
                    "episode_return": self.episode_return,
                    "iteration_returns": list(self.iteration_returns),
                    "best": [float(v) for v in self.best],
                    "buffer_emptied": self.buffer_emptied,
                },
                "candidates": self.candidates.state_dict(),
            }
        )
        self.replay.commit(replay)
        return path

    @classmethod
    def resume(cls, out: str | Path, steps: int | None = None) -> Trainer:
        """The trainer of the run in `out`, at its last checkpoint (progress rows after it are
        dropped, so that the learning curve continues without duplicates); `steps` extends the
        run's budget."""
        run_dir = RunDir(out)
        state = run_dir.read_checkpoint()
        where = run_dir / RunDir.CHECKPOINT
        try:
            config = TrainConfig.from_dict(state["config"])
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(f"{where} holds no usable configuration: {exc}") from exc
        if steps is not None:
            config = replace(config, steps=steps)
        trainer = cls(config, run_dir, fresh=False)
        try:
            trainer.agent.load_state_dict(state["agent"])
            trainer.replay.load(state["replay"], trainer.agent.buffer)
            trainer.schedule.load_state_dict(state["schedule"])
            trainer._apply(trainer.schedule.x)
            trainer.env.unwrapped.restore_episode_state(state["env"])
            if trainer.guide is not None:
                trainer.guide.load_state_dict(state["guide"])
        except (KeyError, ValueError, RuntimeError) as exc:
            raise CheckpointError(f"{where} does not fit this configuration: {exc}") from exc
        trainer.obs = state["obs"].numpy()
        counters = state["counters"]
        trainer.step, trainer.episodes = counters["step"], counters["episodes"]
        trainer.wall_time = counters["wall_time"]
        trainer.episode_return = counters["episode_return"]
        trainer.iteration_returns = list(counters["iteration_returns"])
        trainer.best = tuple(counters["best"])
        trainer.buffer_emptied = counters["buffer_emptied"]
        # none in a checkpoint from before the final selection
        trainer.candidates = Candidates(config.select_top, state.get("candidates", []))
        run_dir.truncate_progress(trainer.step)
        return trainer


def parent_system(config: TrainConfig, env: gym.Env) -> ParentSystem:
    """The run's parent system at strength x0, its gains tuned for the walker of `env`, which
    need not be the registry's default (the compass environment's is Harnack's, a tenth of its
    mass); targets from the resolved configuration, the balance height else the robot's
    standing height."""
    c = config.resolved()
    description = env_description(env)
    body = body_properties(c.robot, description)
    return ParentSystem(
        tune_parent(c.robot, description=description),
        body.standing_height if c.balance_height is None else c.balance_height,
        target_speed=c.target_speed,
        strength=c.x0,
        support_only=c.support_only,
        deadband=c.deadband,
    )


def run_batch(
    trainers: Sequence[Trainer],
    progress: bool = True,
    timings: Timings | None = None,
    eval_process: bool = False,
) -> list[dict[str, Any]]:
    """Train `trainers` (runs of one learner config, e.g. seeds) to their `config.steps`
    together: their agents as one `DDPGBatch`, their environments stepped in turn. Each run's
    iterations, evaluations, schedule, files and checkpoints are its own, as alone; only the
    timing columns see the batch, and `timings` (by default a new one), which the runs share
    since their updates are one. With `eval_process`, each run's evaluations go to a process
    of its own (`rl.learning.evaluation_process`), for a core the batch leaves free: the
    same files, sooner. Returns each run's last evaluation ({} if it had no steps left)."""
    timings = Timings() if timings is None else timings
    for t in trainers:
        t.timings = timings
        t.evaluator = EvaluationProcess(t.config) if eval_process else None
    try:
        return _train_batch(trainers, progress, timings)
    finally:
        for t in trainers:
            if t.evaluator is not None:
                t.evaluator.close()
                t.evaluator = None


def _train_batch(
    trainers: Sequence[Trainer], progress: bool, timings: Timings
) -> list[dict[str, Any]]:
    """`run_batch`'s training, its runs' evaluators in place."""
    learner = DDPGBatch([t.agent for t in trainers])
    settled = [
        t.step >= t.config.steps and (t.run_dir / RunDir.SELECTION).exists() for t in trainers
    ]
    """Per run, whether it was finished and selected before: its final selection stands."""
    for t in trainers:
        t.run_dir.write_config(t.config.to_dict())
        if t.step >= t.config.steps:  # a finished run trains no further: no session to record
            continue
        c, extra = t.config, {}
        if c.init and not t.step:  # a fine-tuned run's first session names its start
            extra["init"] = {"source": c.init, "sha256": c.init_sha256}
        changed = t.run_dir.record_session(t.step, **extra)
        if changed:
            warnings.warn(
                f"{t.run_dir.path} resumes at step {t.step} on other code or versions than it "
                f"began with ({'; '.join(changed)}): its learning curve mixes them",
                MixedRunWarning,
                stacklevel=2,
            )
    last: list[dict[str, Any]] = [{} for _ in trainers]
    iteration: list[tuple[int, int, float] | None] = [None] * len(trainers)
    """Per run, its current iteration's (first step, last step, start time)."""
    total, done = sum(t.config.steps for t in trainers), sum(t.step for t in trainers)
    with tqdm(
        total=total, initial=done, disable=not progress, unit="step", dynamic_ncols=True
    ) as bar:
        while running := [i for i, t in enumerate(trainers) if t.step < t.config.steps]:
            start = time.perf_counter()
            for i in running:
                t = trainers[i]
                if iteration[i] is None:
                    end = min(t.step + t.config.eval_every, t.config.steps)
                    iteration[i] = (t.step, end, start)
            ticks = min(iteration[i][1] - trainers[i].step for i in running)
            steppers = [t if i in running else None for i, t in enumerate(trainers)]
            learner.run(steppers, ticks, timings, functools.partial(bar.update, len(running)))
            now = time.perf_counter()
            for i in running:
                t, (begin, end, started) = trainers[i], iteration[i]
                if t.step < end:
                    continue
                iteration[i] = None
                t.wall_time += now - started
                c = t.config
                checkpoint = t.step % c.checkpoint_every < c.eval_every or t.step >= c.steps
                with timings.part("iteration"):
                    t._end_iteration((t.step - begin) / (now - started))
                    # a checkpoint holds every evaluation before it, as the run's files do
                    row = t.record_evaluations(wait=checkpoint)
                if row is not None:
                    last[i] = row
                    seed = {} if len(trainers) == 1 else {"seed": c.seed}
                    bar.set_postfix(
                        **seed,
                        eval_distance=f"{row['eval_distance']:.2f} m",
                        assistance=f"{row['assistance']:.3f}",
                    )
                if checkpoint:
                    with timings.part("checkpoint"):
                        t.save_checkpoint()
    for t, done in zip(trainers, settled, strict=True):
        if not done:
            t.agent.save(t.run_dir.policy_path())
            with timings.part("selection"):
                t.select_best()
    return last


class SeedListError(GuidewalkError):
    """A list of seeds that `parse_seeds` cannot read."""


_SEED_RANGE = re.compile(r"(\d+)-(\d+)")


def parse_seeds(text: str) -> tuple[int, ...]:
    """The seeds of "N" (0..N-1), "A-B" (A..B) or a comma list such as "0,2,5" (whose items
    may be ranges too); SeedListError for anything else, an empty list or a repeated seed."""
    problem = f"seeds are N (0..N-1), A-B (A <= B) or a comma list such as 0,2,5; got {text!r}"
    text = text.strip()
    if text.isdigit():
        if int(text) == 0:
            raise SeedListError(f"{problem}: N counts seeds, so seed 0 alone is 1 or 0-0")
        seeds: list[int] = list(range(int(text)))
    else:
        seeds = []
        for item in text.split(","):
            item = item.strip()
            match = _SEED_RANGE.fullmatch(item)
            if match and int(match[1]) <= int(match[2]):
                seeds += range(int(match[1]), int(match[2]) + 1)
            elif item.isdigit():
                seeds.append(int(item))
            else:
                raise SeedListError(problem)
    if not seeds or len(set(seeds)) < len(seeds):
        raise SeedListError(problem)
    return tuple(seeds)


def train_seeds(
    config: TrainConfig,
    seeds: Sequence[int],
    out: str | Path,
    resume: bool = False,
    progress: bool = True,
    overwrite: bool = False,
    workers: int = 1,
    eval_process: bool = False,
) -> dict[int, dict[str, Any]]:
    """`train` for each of `seeds` at once, in one batch (`run_batch`): seed S's run in
    out/seed<S> (`RunDir.seed_folder`). With `resume`, each continues from its checkpoint to
    `config.steps`; a new batch refuses, before writing anything, if a folder holds a run,
    unless `overwrite`. `workers` > 1 splits the seeds into that many batches, each in a
    process of its own: one batch trains on one core. `eval_process` evaluates each run in a
    process of its own (`run_batch`). Returns each seed's last evaluation row."""
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    folders = [RunDir.seed_folder(out, seed) for seed in seeds]
    if workers > 1 and len(seeds) > 1:
        if not resume:
            RunDir.refuse_runs(folders, overwrite)  # before any process starts
        groups = [tuple(seeds[i::workers]) for i in range(min(workers, len(seeds)))]
        with ProcessPoolExecutor(max_workers=len(groups)) as pool:
            futures = [
                pool.submit(
                    train_seeds, config, group, out, resume, False, overwrite, 1, eval_process
                )
                for group in groups
            ]
            _follow(futures, folders, len(seeds) * config.steps, progress)
            last = {seed: row for future in futures for seed, row in future.result().items()}
        return {seed: last[seed] for seed in seeds}
    if resume:
        trainers = [Trainer.resume(folder, steps=config.steps) for folder in folders]
    else:
        RunDir.refuse_runs(folders, overwrite)  # before any run is built
        trainers = [
            Trainer(replace(config, seed=seed), folder, overwrite)
            for seed, folder in zip(seeds, folders, strict=True)
        ]
    return dict(zip(seeds, run_batch(trainers, progress, eval_process=eval_process), strict=True))


def _follow(futures: Sequence[Future], folders: Sequence[Path], total: int, show: bool) -> None:
    """A progress bar over the runs in `folders`, from their progress.csv, until `futures`
    are done."""

    def steps() -> int:
        runs = [RunDir(folder) for folder in folders]
        logged = [run.read_progress() for run in runs if (run / RunDir.PROGRESS).exists()]
        return sum(int(rows[-1]["step"]) for rows in logged if rows)

    with tqdm(total=total, disable=not show, unit="step", dynamic_ncols=True) as bar:
        while wait(futures, timeout=5.0).not_done:
            bar.update(steps() - bar.n)
        bar.update(steps() - bar.n)


def train(
    config: TrainConfig,
    out: str | Path,
    resume: bool = False,
    progress: bool = True,
    overwrite: bool = False,
    eval_process: bool = False,
) -> dict[str, Any]:
    """Train (or, with `resume`, continue to `config.steps`) a run in `out`; returns its last
    evaluation row. A new run refuses a folder that holds one unless `overwrite`;
    `eval_process` evaluates in a process of its own (`run_batch`)."""
    if resume:
        trainer = Trainer.resume(out, steps=config.steps)
    else:
        trainer = Trainer(config, out, overwrite=overwrite)
    return trainer.run(progress=progress, eval_process=eval_process)
