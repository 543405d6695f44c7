"""The trainer: environment + reward + parent system + assistance schedule + DDPG.

Training runs in iterations of `eval_every` environment steps. After each one the policy is
evaluated deterministically with no assistance (that is the learning curve), and the schedule
decides the next assistance vector x = (balance, propulsion) from the iteration's returns and, for
the curriculum, from trial rollouts at lower x. Checkpoints pickle the whole training state
(agent with its replay buffer and generators, schedule, the training environment mid-episode,
counters) to a temporary file and rename it, so `resume` continues exactly where it stopped: with
the same seed, a resumed run's learning curve equals an uninterrupted one on CPU.
"""

from __future__ import annotations

import copy
import csv
import json
import os
import pickle
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import rl  # noqa: F401  (registers the environments)
from controllers.parent import ParentSystem, body_properties, tune_parent
from controllers.schedules import Schedule, make_schedule
from rl.ddpg import DDPG, DDPGConfig
from rl.evaluation import Rollout, evaluate_policy, summarise
from robots.compass import CompassParams, compass_description
from robots.description import RobotDescription
from robots.registry import get_robot
from toolbox.errors import GuidewalkError

__all__ = [
    "DISTANCE_REWARD",
    "REWARDS",
    "CheckpointError",
    "TrainConfig",
    "Trainer",
    "evaluate_run",
    "load_policy",
    "make_env",
    "parent_system",
    "reward_weights",
    "train",
]

CHECKPOINT = "checkpoint.pkl"
POLICY = "policy.pt"
BEST_POLICY = "best_policy.pt"
"""The policy of the best unassisted evaluation so far (farthest without a fall), kept as
Stable-Baselines3's EvalCallback keeps best_model: off-policy learners can lose a gait they
found, and a researcher wants the one they saw walk."""
FORMAT_VERSION = 1
PROGRESS_FIELDS = (
    "step",
    "eval_return",
    "eval_distance",
    "eval_fell",
    "assistance",
    "x",
    "train_return",
    "episodes",
    "steps_per_s",
    "wall_time",
)

_PENALTIES = {"jerk": 0.001, "fall": 10.0, "distance": 1.0}
REWARDS: dict[str, dict[str, float]] = {
    # Harnack et al.'s weights: jerk 0.001, fall 10, final distance 1, and the shaping term 0.01
    # (0.005 each when combined).
    "or": {"or": 0.01, **_PENALTIES},
    "for": {"for": 0.01, **_PENALTIES},
    "or+for": {"or": 0.005, "for": 0.005, **_PENALTIES},
}
"""Reward presets by the name `guidewalk train --reward` takes."""

DISTANCE_REWARD = {"infant-planar": "progress"}
"""Per robot, how the presets pay the distance walked where it is not Harnack's "final" (all of
it at the episode's last step): "progress" pays each step's share as it accrues
(`rl.reward_terms`), the same undiscounted return. Measured on the infant (p+or, help withdrawn
linearly over the first 50k of 500k steps, buffer emptied then, seeds 0-2): the farthest
unassisted evaluations without a fall went 4.83, 7.50 and 14.31 m with "progress", against
6.70, 2.44 and 2.17 m with "final" (README, "The infant's legs"). The compass is left as
measured for its experiment."""

TARGET_SPEED = {"compass": 0.8, "infant-planar": 0.5, "infant": 0.5, "bolt": 0.5, "mimo": 0.5}
"""Walking speed (m/s) the parent leads towards: the virtual-gravity compass walks at about
0.8 m/s; a toddler at about 0.5 m/s."""

_WITHDRAW_WITHIN_BUDGET = {
    "max_step_fraction": 1.0,
    "zero_tolerance": 0.25,
    "epsilon": 0.25,
    "max_stage_iterations": 1,
}
CURRICULUM: dict[str, dict[str, Any]] = {
    # Yu's parameters assume thousands of iterations: steps of at most 10 % of |x| need about 90
    # searches to reach |x| < 1e-4 |x0|, while 100k steps at eval_every = 5000 give 19. The
    # compass needs the help gone early: DDPG learns to lean on the balance "catch", and only
    # unassisted training makes a gait. So a search may step straight to x = 0, one runs after
    # every iteration (the retain level still guards each step down), and |x| below a quarter
    # of |x0| counts as none. Measured at 100k steps (WARMUP 0.05), seeds 0-4: the help is gone
    # at 5k-55k steps; best unassisted evaluations 11.0, 9.9, 9.3, 8.6, 6.9 m without a fall
    # (median 9.3 m; the virtual-gravity gait walks 7.65 m); final policies fall on seeds 0-2
    # (best_policy.pt keeps the gait). Seeds 5-7: 6.5 m, 8.5 m and none (x stalls at 0.26 |x0|).
    # Steps of half |x| gave 6.9, 6.0, 8.1 m on seeds 0-2; tolerances of 0.05 and 0.1 |x0| let
    # the search stall at |x| ~ 0.2 |x0|, where the policy still needs the catch.
    "compass": _WITHDRAW_WITHIN_BUDGET,
    # The infant's 500k steps give 80 iterations after its warm-up, still too few for Yu's
    # steps: the compass's parameters, not tuned for the infant. With the accrued distance
    # (DISTANCE_REWARD), seeds 1 and 2 reach x = 0 at 295k and 245k steps and then walk 5.05
    # and 5.14 m without a fall; seed 0 stalls at 0.39 |x0|. A linear withdrawal over the
    # first 50k steps went farther (README, "The infant's legs").
    "infant-planar": _WITHDRAW_WITHIN_BUDGET,
}
"""Per robot, `CurriculumParams` fields that replace Yu's defaults (schedule_params override)."""

WARMUP = {"compass": 0.05}
"""Per robot, the share of `steps` trained at x0 before the curriculum starts, where it is not
20 %: the compass's curriculum may start after the first iteration (5k of 100k steps); its
reference return is measured then, or later while it is not yet positive. With 10 % instead,
seed 1 walked at best 4.4 m rather than 9.9 m; seeds 0, 2 and 3 ran the same (as far as
checked), since their help first steps down at 10k steps or later anyway."""

REFILL = {"infant-planar": 5_000}
"""Per robot, the transitions the replay buffer must hold again before the updates resume,
after it is emptied when the help first reaches x = 0 (`TrainConfig.refill`). The helped
transitions' next states carry the parent's forces: an off-policy critic replaying them goes
on predicting help that is gone. Measured on the infant (p+or, help withdrawn linearly over
the first 50k of 500k steps, seed 0): with the 1M-transition buffer kept, unassisted training
episodes lasted 50-130 steps for the next 130k steps; emptied, they lasted 300-800 steps
within 40k, and evaluations went up to 6.7 m without a fall (README, "The infant's legs"; both
measured with the final distance).
The compass is left as measured for its experiment."""

BALANCE = {"compass": (0.97, True)}
"""Per robot, (target height (m), support only) of the parent's balance where the standing
height and a two-sided hold are not what a parent does. A walking compass's hip never reaches
its standing height (l + r = 1.02 m in the environment): in the virtual-gravity gait it vaults
between 0.974 m at double support and 1.02 m at mid-stance. Held two-sided at 1.0 m, the PD
would push it up and down by more than its weight through every step, dynamics that the
unassisted walker does not have; so the compass's parent only holds the hip up, from below
0.97 m (legs about 0.6 rad apart), and leaves a walking gait alone."""


class CheckpointError(GuidewalkError):
    """A checkpoint that cannot be read, or belongs to another run's configuration."""


def reward_weights(name: str, distance: str = "final") -> dict[str, float]:
    """The weights of preset `name`, its distance term paid as `distance` says ("final" or
    "progress", see DISTANCE_REWARD)."""
    if name not in REWARDS:
        raise ValueError(f"unknown reward {name!r}; choose from {', '.join(REWARDS)}")
    weights = dict(REWARDS[name])
    if distance == "progress":
        weights["progress"] = weights.pop("distance")
    elif distance != "final":
        raise ValueError(f'distance_reward must be "final" or "progress", got {distance!r}')
    return weights


@dataclass(frozen=True)
class TrainConfig:
    """One training run."""

    robot: str = "compass"
    """Robot name (`guidewalk robots`); its environment is the registry's."""
    reward: str = "or"
    """Reward preset: "or", "for" or "or+for" (see REWARDS)."""
    distance_reward: str | None = None
    """How the preset pays the distance walked: "final" at the episode's last step (Harnack),
    "progress" step by step as it accrues; None takes DISTANCE_REWARD of the robot, else
    "final"."""
    automaton: str = "harnack"
    """Automaton variant of the orthant reward."""
    parent: str = "tuned"
    """"tuned": the parent system with CasADi-tuned gains; "none": no help."""
    schedule: str = "curriculum"
    """How the help is withdrawn: "curriculum", "linear", "exponential" or "constant"."""
    schedule_params: Mapping[str, Any] = field(default_factory=dict)
    """Extra arguments of the schedule (e.g. decay_steps, half_life); decays default to
    withdrawing the help by `withdraw_steps`, the curriculum to Yu's `CurriculumParams`
    updated with CURRICULUM of the robot."""
    withdraw_steps: int | None = None
    """Steps by which the linear schedule reaches x = 0 and the exponential one 1 % of x0;
    None is 80 % of `steps`. The curriculum withdraws as fast as the learner allows."""
    refill: int | None = None
    """When the help first reaches x = 0, empty the replay buffer and pause the updates until
    it holds `refill` unassisted transitions (see REFILL); 0 keeps the buffer, None takes
    REFILL of the robot, else 0."""
    x0: tuple[float, float] = (1.0, 1.0)
    """Initial assistance (balance, propulsion), as multiples of the tuned gains."""
    steps: int = 100_000
    """Environment steps of training."""
    seed: int = 0
    eval_every: int = 5_000
    """Steps per training iteration, each followed by an unassisted evaluation."""
    eval_episodes: int = 1
    """Evaluation rollouts (the compass starts deterministically: one is enough)."""
    trial_episodes: int = 1
    """Rollouts per curriculum trial point."""
    checkpoint_every: int = 20_000
    """Steps between checkpoints (taken at the end of the iteration that passes them)."""
    warmup_steps: int | None = None
    """Steps trained at x0 before the curriculum starts withdrawing the help, since its
    reference return is that of a policy that succeeds with help (Yu et al.); None is 20 % of
    `steps` (WARMUP of the robot where it says otherwise)."""
    target_speed: float | None = None
    """Propulsion target (m/s); None takes TARGET_SPEED of the robot."""
    balance_height: float | None = None
    """Balance target height of the pelvis (m, in the environment's frame); None takes BALANCE
    of the robot, else its standing height."""
    support_only: bool | None = None
    """Whether balance only holds the pelvis up, from below `balance_height`
    (`ParentSystem(support_only=True)`); None takes BALANCE of the robot, else False."""
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    """Extra keyword arguments of the environment."""
    ddpg: DDPGConfig = field(default_factory=lambda: DDPGConfig(hidden=(64, 64)))
    """DDPG's hyperparameters (64-64 networks by default: the compass is a small task)."""

    def __post_init__(self) -> None:
        self.weights()
        if self.parent not in ("tuned", "none"):
            raise ValueError(f'parent must be "tuned" or "none", got {self.parent!r}')
        for name in ("steps", "eval_every", "eval_episodes", "trial_episodes", "checkpoint_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.withdraw_steps is not None and self.withdraw_steps < 1:
            raise ValueError(f"withdraw_steps must be at least 1, got {self.withdraw_steps}")
        if self.refill is not None and self.refill < 0:
            raise ValueError(f"refill must be at least 0, got {self.refill}")
        if self.warmup_steps is not None and not 0 <= self.warmup_steps < self.steps:
            raise ValueError(f"warmup_steps must lie in [0, steps), got {self.warmup_steps}")
        get_robot(self.robot)

    def weights(self) -> dict[str, float]:
        """The reward terms' weights of this run."""
        distance = self.distance_reward or DISTANCE_REWARD.get(self.robot, "final")
        return reward_weights(self.reward, distance)

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["schedule_params"] = dict(self.schedule_params)
        data["env_kwargs"] = dict(self.env_kwargs)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrainConfig:
        """The configuration of a config.json; fields this version does not know (another
        version's, or a fork's) are left out, here and in `ddpg`."""
        values = _known(cls, data)
        ddpg = _known(DDPGConfig, values.get("ddpg", {}))
        ddpg["hidden"] = tuple(ddpg.get("hidden", (64, 64)))
        values["ddpg"] = DDPGConfig(**ddpg)
        values["x0"] = tuple(values.get("x0", (1.0, 1.0)))
        return cls(**values)


class Trainer:
    """Holds a run's state; `run()` trains to `config.steps`, checkpointing on the way."""

    def __init__(self, config: TrainConfig, out: str | Path) -> None:
        self.config = config
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        c = config
        self.eval_env = make_env(c)
        self.mass = body_properties(c.robot, env_description(self.eval_env)).mass
        self.parent = parent_system(c, self.eval_env) if c.parent == "tuned" else None
        self.env = make_env(c, self.parent)
        self.agent = DDPG((self.env.observation_space, self.env.action_space), c.ddpg, c.seed)
        self.schedule = self._make_schedule()
        self._apply(self.schedule.x)
        self.step = 0
        self.episodes = 0
        self.wall_time = 0.0
        self.best_distance = -np.inf
        self.refill = REFILL.get(c.robot, 0) if c.refill is None else c.refill
        self.buffer_emptied = False
        """Whether the replay buffer was emptied when the help reached 0 (see REFILL)."""
        self.obs, _ = self.env.reset(seed=c.seed)
        self.episode_return = 0.0
        self.iteration_returns: list[float] = []
        self._writer = None

    # -- construction ------------------------------------------------------------------------

    def _make_schedule(self) -> Schedule:
        """The configured schedule from x0; with no parent, a constant zero."""
        c = self.config
        if self.parent is None:
            return make_schedule("constant", np.zeros(2))
        x0 = np.array(c.x0, dtype=float)
        params = dict(c.schedule_params)
        withdraw = 0.8 * c.steps if c.withdraw_steps is None else c.withdraw_steps
        if c.schedule == "linear":
            params.setdefault("decay_steps", max(1, int(withdraw)))
        elif c.schedule == "exponential":
            params.setdefault("half_life", withdraw / np.log2(100.0))
        elif c.schedule == "curriculum":
            params = {**CURRICULUM.get(c.robot, {}), **params}
        return make_schedule(c.schedule, x0, **params)

    def _apply(self, x: np.ndarray) -> None:
        if self.parent is not None:
            self.parent.strength = x

    # -- training ----------------------------------------------------------------------------

    def run(self, progress: bool = True) -> dict[str, Any]:
        """Train to `config.steps`; returns the last evaluation."""
        c = self.config
        self._write_config()
        last: dict[str, Any] = {}
        with tqdm(
            total=c.steps, initial=self.step, disable=not progress, unit="step", dynamic_ncols=True
        ) as bar:
            while self.step < c.steps:
                start, begin = time.perf_counter(), self.step
                for _ in range(min(c.eval_every, c.steps - self.step)):
                    self._env_step()
                    bar.update()
                elapsed = time.perf_counter() - start
                self.wall_time += elapsed
                last = self._end_iteration((self.step - begin) / elapsed)
                bar.set_postfix(
                    eval_distance=f"{last['eval_distance']:.2f} m",
                    assistance=f"{last['assistance']:.3f}",
                )
                if self.step % c.checkpoint_every < c.eval_every or self.step >= c.steps:
                    self.save_checkpoint()
        self.agent.save(self.out / POLICY)
        return last

    def _env_step(self) -> None:
        action = self.agent.act(self.obs, explore=True)
        next_obs, reward, terminated, truncated, _ = self.env.step(action)
        transition = (self.obs, action, float(reward), next_obs, terminated, truncated)
        if self.buffer_emptied and self.agent.buffer.size + 1 < self.refill:
            self.agent.store(*transition)  # refilling: updates resume at `refill` transitions
        else:
            self.agent.observe(*transition)
        self.episode_return += float(reward)
        self.step += 1
        if terminated or truncated:
            self.iteration_returns.append(self.episode_return)
            self.episodes += 1
            self.episode_return = 0.0
            self.obs, _ = self.env.reset()
        else:
            self.obs = next_obs

    def _end_iteration(self, steps_per_s: float) -> dict[str, Any]:
        evaluation = self.evaluate(assistance=None)
        train_return = (
            float(np.mean(self.iteration_returns))
            if self.iteration_returns
            else self.episode_return
        )
        self.iteration_returns = []
        c = self.config
        warmup = (
            round(WARMUP.get(c.robot, 0.2) * c.steps) if c.warmup_steps is None else c.warmup_steps
        )
        warming_up = c.schedule == "curriculum" and self.step < warmup
        if not warming_up:
            self._apply(
                self.schedule.update(self.step, evaluate=self._trial, average_return=train_return)
            )
        x = self.schedule.x
        if self.refill and self.parent is not None and not x.any() and not self.buffer_emptied:
            self.agent.buffer.clear()
            self.buffer_emptied = True
        row = {
            "step": self.step,
            "eval_return": evaluation["return"],
            "eval_distance": evaluation["distance_10s"],
            "eval_fell": evaluation["falls"],
            "assistance": float(np.linalg.norm(x)),
            "x": " ".join(f"{v:.6g}" for v in x),
            "train_return": train_return,
            "episodes": self.episodes,
            "steps_per_s": steps_per_s,
            "wall_time": self.wall_time,
        }
        if evaluation["falls"] == 0 and evaluation["distance_10s"] > self.best_distance:
            self.best_distance = evaluation["distance_10s"]
            self.agent.save(self.out / BEST_POLICY)
        self._append_progress(row)
        self._write_schedule_log()
        self._log_scalars(row)
        return row

    def evaluate(self, assistance: np.ndarray | None, episodes: int | None = None) -> dict:
        """Deterministic rollouts on the evaluation environment, unassisted unless
        `assistance` (an x) is given."""
        c = self.config
        env = self.eval_env.unwrapped
        if assistance is not None and self.parent is not None:
            helper = copy.deepcopy(self.parent)  # its own state, beside the training env's
            helper.strength = assistance
            env.set_assistance(helper)
        else:
            env.set_assistance(None)
        rollouts: list[Rollout] = evaluate_policy(
            self.eval_env, self._policy, episodes or c.eval_episodes, seed=c.seed + 10_000
        )
        return summarise(rollouts, self.mass)

    def _trial(self, x: np.ndarray) -> float:
        """The curriculum's evaluate(x): mean return of rollouts at assistance x."""
        return float(self.evaluate(x, self.config.trial_episodes)["return"])

    def _policy(self, obs: np.ndarray) -> np.ndarray:
        return self.agent.predict(obs)[0]

    # -- files -------------------------------------------------------------------------------

    def _log_scalars(self, row: dict[str, Any]) -> None:
        if self._writer is None:
            from torch.utils.tensorboard import SummaryWriter

            self._writer = SummaryWriter(str(self.out / "tensorboard"))
        for key in ("eval_return", "eval_distance", "assistance", "train_return", "steps_per_s"):
            self._writer.add_scalar(key, row[key], row["step"])
        self._writer.flush()

    def _write_config(self) -> None:
        (self.out / "config.json").write_text(json.dumps(self.config.to_dict(), indent=2))

    def _append_progress(self, row: dict[str, Any]) -> None:
        path = self.out / "progress.csv"
        new = not path.exists()
        with path.open("a", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=PROGRESS_FIELDS)
            if new:
                writer.writeheader()
            writer.writerow(row)

    def _write_schedule_log(self) -> None:
        log = [record.to_dict() for record in self.schedule.log]
        _atomic_write(self.out / "schedule_log.json", json.dumps(log, indent=1).encode())

    def save_checkpoint(self) -> Path:
        """Everything the next steps depend on, pickled to a temporary file and renamed."""
        state = {
            "format": FORMAT_VERSION,
            "config": self.config.to_dict(),
            "agent": self.agent.state_dict(),
            "schedule": self.schedule.state_dict(),
            "env": self.env,
            "parent": self.parent,
            "obs": self.obs,
            "counters": {
                "step": self.step,
                "episodes": self.episodes,
                "wall_time": self.wall_time,
                "episode_return": self.episode_return,
                "iteration_returns": self.iteration_returns,
                "best_distance": self.best_distance,
                "buffer_emptied": self.buffer_emptied,
            },
        }
        path = self.out / CHECKPOINT
        _atomic_write(path, pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))
        return path

    @classmethod
    def resume(cls, out: str | Path, steps: int | None = None) -> Trainer:
        """The trainer of the run in `out`, at its last checkpoint (progress rows after it are
        dropped, so that the learning curve continues without duplicates); `steps` extends the
        run's budget."""
        out = Path(out)
        state = _read_checkpoint(out / CHECKPOINT)
        try:
            config = TrainConfig.from_dict(state["config"])
        except (KeyError, TypeError, ValueError) as exc:
            raise CheckpointError(
                f"{out / CHECKPOINT} holds no usable configuration: {exc}"
            ) from exc
        if steps is not None:
            config = replace(config, steps=steps)
        trainer = cls(config, out)
        try:
            trainer.agent.load_state_dict(state["agent"])
            trainer.schedule.load_state_dict(state["schedule"])
        except (KeyError, ValueError, RuntimeError) as exc:
            raise CheckpointError(
                f"{out / CHECKPOINT} does not fit this configuration: {exc}"
            ) from exc
        trainer.env.close()
        trainer.env, trainer.parent, trainer.obs = state["env"], state["parent"], state["obs"]
        counters = state["counters"]
        trainer.step, trainer.episodes = counters["step"], counters["episodes"]
        trainer.wall_time, trainer.episode_return = (
            counters["wall_time"],
            counters["episode_return"],
        )
        trainer.iteration_returns = list(counters["iteration_returns"])
        trainer.best_distance = counters["best_distance"]
        trainer.buffer_emptied = counters.get("buffer_emptied", False)
        _truncate_progress(out / "progress.csv", trainer.step)
        return trainer


def make_env(config: TrainConfig, assistance: ParentSystem | None = None) -> gym.Env:
    """The run's environment: its robot's, with its reward and automaton, helped by
    `assistance` (None: unassisted, as every evaluation is)."""
    return gym.make(
        get_robot(config.robot).env_id,
        rewards=config.weights(),
        automaton=config.automaton,
        assistance=assistance,
        **dict(config.env_kwargs),
    )


def parent_system(config: TrainConfig, env: gym.Env) -> ParentSystem:
    """The run's parent system at strength x0, its gains tuned for the walker of `env`, which
    need not be the registry's default (the compass environment's is Harnack's, a tenth of its
    mass); targets from the configuration, else the robot's TARGET_SPEED and BALANCE."""
    c = config
    description = env_description(env)
    body = body_properties(c.robot, description)
    speed = TARGET_SPEED.get(c.robot, 0.5) if c.target_speed is None else c.target_speed
    height, support = BALANCE.get(c.robot, (body.standing_height, False))
    return ParentSystem(
        tune_parent(c.robot, description=description),
        height if c.balance_height is None else c.balance_height,
        target_speed=speed,
        strength=c.x0,
        support_only=support if c.support_only is None else c.support_only,
    )


def env_description(env: gym.Env) -> RobotDescription | None:
    """The robot description an environment was built from, when it is not the registry's
    default: the legged environments keep theirs, the compass its parameters."""
    unwrapped = env.unwrapped
    description = getattr(unwrapped, "description", None)
    if isinstance(description, RobotDescription):
        return description
    params = getattr(unwrapped, "params", None)
    if isinstance(params, CompassParams):
        return compass_description(params)
    return None


def _known(cls: type, data: Mapping[str, Any]) -> dict[str, Any]:
    names = {f.name for f in fields(cls)}
    return {k: v for k, v in data.items() if k in names}


def _atomic_write(path: Path, payload: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as handle:
        handle.write(payload)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def _read_checkpoint(path: Path) -> dict[str, Any]:
    if not path.exists():
        raise FileNotFoundError(f"no checkpoint at {path}")
    try:
        with path.open("rb") as handle:
            state = pickle.load(handle)
    except Exception as exc:  # a truncated or foreign file can fail in many ways
        raise CheckpointError(f"{path} is corrupted or not a guidewalk checkpoint ({exc})") from exc
    if not isinstance(state, dict) or state.get("format") != FORMAT_VERSION:
        found = state.get("format") if isinstance(state, dict) else type(state).__name__
        raise CheckpointError(
            f"{path} has checkpoint format {found!r}; this guidewalk reads {FORMAT_VERSION}"
        )
    return state


def _truncate_progress(path: Path, step: int) -> None:
    if not path.exists():
        return
    with path.open(newline="") as handle:
        rows = [row for row in csv.DictReader(handle) if int(row["step"]) <= step]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=PROGRESS_FIELDS)
        writer.writeheader()
        writer.writerows(rows)


def train(
    config: TrainConfig, out: str | Path, resume: bool = False, progress: bool = True
) -> dict[str, Any]:
    """Train (or, with `resume`, continue to `config.steps`) a run in `out`; returns its last
    evaluation row."""
    trainer = Trainer.resume(out, steps=config.steps) if resume else Trainer(config, out)
    return trainer.run(progress=progress)


def load_policy(out: str | Path, best: bool = False) -> tuple[DDPG, TrainConfig]:
    """The trained agent of a run (its final policy, or with `best` the one of its best
    unassisted evaluation) and its configuration."""
    out = Path(out)
    config_path, policy_path = out / "config.json", out / (BEST_POLICY if best else POLICY)
    for path in (config_path, policy_path):
        if not path.exists():
            raise FileNotFoundError(f"{path} not found: is {out} a finished guidewalk run?")
    config = TrainConfig.from_dict(json.loads(config_path.read_text()))
    try:
        agent = DDPG.load(policy_path)
    except Exception as exc:
        raise CheckpointError(f"{policy_path} cannot be loaded ({exc})") from exc
    return agent, config


def evaluate_run(
    out: str | Path, episodes: int = 3, seed: int = 0, best: bool = False
) -> dict[str, Any]:
    """Unassisted deterministic rollouts of a run's final (or best) policy: gait metrics
    (means over the episodes) and each episode's distance and fall."""
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    agent, config = load_policy(out, best=best)
    env = make_env(config)
    try:
        rollouts = evaluate_policy(env, lambda obs: agent.predict(obs)[0], episodes, seed)
        mass = body_properties(config.robot, env_description(env)).mass
    finally:
        env.close()
    return {
        "run": str(out),
        "robot": config.robot,
        "reward": config.reward,
        "parent": config.parent,
        "policy": BEST_POLICY if best else POLICY,
        **summarise(rollouts, mass),
        # the means hide a policy that walks 15 m from one start and stands from the next
        "episode_distances": [r.distance for r in rollouts],
        "episode_falls": [r.fell for r in rollouts],
    }
