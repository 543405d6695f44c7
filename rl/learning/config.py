"""What one training run is: `TrainConfig`, its reward presets, and the environment it builds.

A configuration may leave robot-dependent fields at None; `TrainConfig.resolved()` fills them
from the robot's profile (`rl.profiles`), and the trainer writes the resolved configuration to
the run's config.json, so that a run is evaluated and resumed with the settings it was trained
with, whatever the profiles say later. `dataclasses.replace(config, robot=...)` on an unresolved
configuration takes the new robot's defaults.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import gymnasium as gym

import rl  # noqa: F401  (registers the environments)
from controllers.assistance import Assistance
from controllers.parent import check_deadband, parent_axes
from controllers.stepping import tuned_robots
from rl.envs.reward_terms import check_weights
from rl.learning.ddpg import DDPGConfig
from rl.profiles import RobotProfile, profile
from robots.compass import CompassParams, compass_description
from robots.description import RobotDescription
from toolbox.arguments import check_numbers, numeric_parameters
from toolbox.errors import GuidewalkError

__all__ = [
    "PARENTS",
    "PRESET_TERMS",
    "REWARDS",
    "GuideError",
    "TrainConfig",
    "default_learner",
    "env_description",
    "make_env",
    "reward_weights",
]

_PENALTIES = {"jerk": 0.001, "fall": 10.0, "distance": 1.0}
REWARDS: dict[str, dict[str, float]] = {
    # Harnack et al.'s weights: jerk 0.001, fall 10, final distance 1, and the shaping term 0.01
    # (0.005 each when combined).
    "or": {"or": 0.01, **_PENALTIES},
    "for": {"for": 0.01, **_PENALTIES},
    "or+for": {"or": 0.005, "for": 0.005, **_PENALTIES},
}
"""Reward presets by the name `guidewalk train --reward` takes; a robot's profile adds its gait
terms (`RobotProfile.gait_rewards`) to each."""
PRESET_TERMS = frozenset({"progress", *(term for weights in REWARDS.values() for term in weights)})
"""The terms the presets set (the distance paid at the end or as "progress"); every other term
of `rl.envs.reward_terms` is a gait term, added by the profile or the run."""


PARENTS = ("tuned", "none", "stepping")
"""The parent's kinds of help (`TrainConfig.parent`)."""
TEACHER = "stepping"
"""`TrainConfig.init` that starts a run from the robot's stepping controller, cloned."""


def reward_weights(
    name: str, distance: str = "final", extra: Mapping[str, float] | None = None
) -> dict[str, float]:
    """The weights of preset `name`, its distance term paid as `distance` says ("final" at the
    episode's last step, or "progress" as it accrues), with the terms of `extra` added."""
    if name not in REWARDS:
        raise ValueError(f"unknown reward {name!r}; choose from {', '.join(REWARDS)}")
    weights = dict(REWARDS[name])
    if distance == "progress":
        weights["progress"] = weights.pop("distance")
    elif distance == "none":
        del weights["distance"]
    elif distance != "final":
        raise ValueError(f'distance_reward must be "final", "progress" or "none", got {distance!r}')
    for term, weight in check_weights(extra or {}).items():
        weights[term] = weights.get(term, 0.0) + weight
    return weights


class GuideError(GuidewalkError):
    """A run guided by the stepping controller (parent "stepping") that it cannot drive."""


def default_learner(robot: str, td3: bool = False, **overrides: Any) -> DDPGConfig:
    """The learner of `robot`'s runs: DDPGConfig's defaults under the profile's `learner`
    settings, under `overrides`; with `td3`, TD3's refinements (`DDPGConfig.td3`)."""
    options = {**profile(robot).learner, **overrides}
    return DDPGConfig.td3(**options) if td3 else DDPGConfig(**options)


@dataclass(frozen=True)
class TrainConfig:
    """One training run; None fields take the robot's profile (`resolved`)."""

    robot: str = "compass"
    """Robot name (`guidewalk robots`), one with a profile in `rl.profiles`."""
    reward: str = "or"
    """Reward preset: "or", "for" or "or+for" (see REWARDS)."""
    distance_reward: str | None = None
    """How the preset pays the distance walked: "final" at the episode's last step (Harnack),
    "progress" step by step as it accrues, "none" not at all (where gait terms carry the task);
    None takes the profile's."""
    rewards: Mapping[str, float] | None = None
    """The reward terms' weights, overriding the preset; None: the preset with the distance
    reward and `gait_rewards` (what `resolved` writes here)."""
    gait_rewards: Mapping[str, float] | None = None
    """The reward terms added to the preset (e.g. {"alive": 0.1}); None takes the profile's
    (`RobotProfile.gait_rewards`)."""
    automaton: str = "harnack"
    """Automaton variant of the orthant reward."""
    parent: str = "tuned"
    """"tuned": the parent system with CasADi-tuned gains; "none": no help; "stepping": the
    stepping controller guides, its share of the executed action withdrawn by the schedule
    (`rl.learning.guide`)."""
    imitation: float = 0.0
    """With parent "stepping": 0 executes the controller's action blended into the policy's;
    w > 0 executes the policy's own and adds to each step's reward up to w (times the guide's
    share) for its closeness to the controller's action (`rl.learning.guide`)."""
    schedule: str | None = None
    """How the help is withdrawn: "curriculum", "linear", "exponential" or "constant"; None
    takes the profile's."""
    schedule_params: Mapping[str, Any] = field(default_factory=dict)
    """Extra arguments of the schedule (e.g. decay_steps, half_life); decays default to
    withdrawing the help by `withdraw_steps`, the curriculum to Yu's `CurriculumParams`
    updated with the profile's."""
    withdraw_steps: int | None = None
    """Steps by which the linear schedule reaches x = 0 and the exponential one 1 % of x0;
    None is the profile's share of `steps` (`RobotProfile.withdraw`). The curriculum withdraws
    as fast as the learner allows."""
    refill: int | None = None
    """When the help first reaches x = 0, empty the replay buffer and pause the updates until
    it holds `refill` unassisted transitions (a run the stepping guide helps: only if given); 0
    keeps the buffer, None takes the profile's."""
    mirror: bool | None = None
    """Add every transition's left-right mirror image to the replay buffer (`rl.envs.mirror`);
    None takes the profile's."""
    x0: tuple[float, float] | None = None
    """Initial assistance (balance, propulsion), as multiples of the tuned gains (the stepping
    guide's share is |x| / |x0|, 1 at the start); None takes the profile's."""
    steps: int = 100_000
    """Environment steps of training."""
    seed: int = 0
    """Seed of the learner (its networks and exploration) and of the training episodes'
    starts; the evaluations start from seed + 10000."""
    eval_every: int = 5_000
    """Steps per training iteration, each followed by an unassisted evaluation."""
    eval_episodes: int = 5
    """Unassisted evaluation rollouts after each iteration, from perturbed starts (the
    profile's `eval_reset_noise`): their median distance is the learning curve, and the best
    policy is the one inside the gait band, then with the highest success rate, walking
    forward, the most gait-band criteria met and the farthest median distance
    (`selection_rank`)."""
    trial_episodes: int = 1
    """Rollouts per curriculum trial point."""
    select_top: int = 5
    """The policies of the best iterations' evaluations kept as candidates; when training
    ends each is evaluated again from `select_starts` other starts, and the best of those
    (the same ranking) becomes best_policy.pt. Ranked on 5 starts alone, the best of 100
    evaluations is the luckiest as much as the best: its success from the next 20 starts is
    lower. 0: best_policy.pt is the iterations' best."""
    select_starts: int = 20
    """Starts of the final selection's evaluation of each candidate (start seeds from seed
    + 20000, apart from the iterations' and from `guidewalk evaluate`'s)."""
    checkpoint_every: int = 20_000
    """Steps between checkpoints (taken at the end of the iteration that passes them)."""
    warmup_steps: int | None = None
    """Steps trained at x0 before the curriculum starts withdrawing the help, since its
    reference return is that of a policy that succeeds with help (Yu et al.); None is the
    profile's share of `steps`."""
    target_speed: float | None = None
    """Propulsion target (m/s); None takes the profile's."""
    balance_height: float | None = None
    """Balance target height of the pelvis (m, in the environment's frame); None takes the
    profile's, else its standing height (filled in when the parent is built)."""
    support_only: bool | None = None
    """Whether balance only holds the pelvis up, from below `balance_height`
    (`ParentSystem(support_only=True)`); None takes the profile's, else False."""
    deadband: Mapping[str, float] | None = None
    """Per balance axis, the error the parent leaves alone (`ParentSystem`'s deadband, e.g.
    {"roll": 0.05, "pitch": 0.05}); None takes the profile's."""
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    """Keyword arguments of the environment, over the profile's (unless `env_complete`)."""
    env_complete: bool = False
    """Whether `env_kwargs` are all the environment's arguments, the profile's merged in once
    (`resolved`, and so every run's config.json): a run then keeps the environment it was
    trained in when the profile changes later."""
    ddpg: DDPGConfig | None = None
    """DDPG's hyperparameters; None: `default_learner` of the robot."""
    init: str | None = None
    """The policy to fine-tune (`rl.learning.fine_tuning`): a run folder (its best policy, else
    its final one), a policy file, a shipped policy's name such as infant-planar/p+or, or
    "stepping": the robot's stepping controller, cloned by DAgger (`rl.learning.cloning`). The
    actor, the critic where the source keeps one, and the first `learning_starts` steps'
    actions (plus the exploration noise) come from it; a run records its file's absolute path
    (a shipped one's name)."""
    init_sha256: str | None = None
    """The SHA-256 of `init`'s file (of the stepping gains' file for "stepping"), which the
    trainer records; a run trained again from its config.json refuses a file that has changed
    since."""

    def __post_init__(self) -> None:
        if self.parent not in PARENTS:
            raise ValueError(f"parent must be one of {', '.join(PARENTS)}, got {self.parent!r}")
        for name in (
            "steps",
            "eval_every",
            "eval_episodes",
            "trial_episodes",
            "checkpoint_every",
            "select_starts",
        ):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)}")
        if self.imitation < 0.0:
            raise ValueError(f"imitation must be at least 0, got {self.imitation}")
        if self.imitation and self.parent != "stepping":
            raise GuideError(
                f'imitation pays closeness to the stepping controller: it needs parent "stepping",'
                f" not {self.parent!r}"
            )
        if self.select_top < 0:
            raise ValueError(f"select_top must be at least 0, got {self.select_top}")
        if self.withdraw_steps is not None and self.withdraw_steps < 1:
            raise ValueError(f"withdraw_steps must be at least 1, got {self.withdraw_steps}")
        if self.refill is not None and self.refill < 0:
            raise ValueError(f"refill must be at least 0, got {self.refill}")
        if self.warmup_steps is not None and not 0 <= self.warmup_steps < self.steps:
            raise ValueError(f"warmup_steps must lie in [0, steps), got {self.warmup_steps}")
        p = self.profile()
        if self.deadband:
            check_deadband(self.deadband, parent_axes(self.robot))
        if self.parent == "stepping" or self.init == TEACHER:
            _check_guide(p, self.environment_arguments())
        if self.ddpg is None:
            object.__setattr__(self, "ddpg", default_learner(self.robot))
        if self.env_kwargs or self.mirror or self.ddpg.mirror_loss:
            # here rather than in the trainer, so that no run folder is made for them
            _check_environment(p, self.env_kwargs, bool(self.mirror or self.ddpg.mirror_loss))
        self.weights()

    def profile(self) -> RobotProfile:
        return profile(self.robot)

    def weights(self) -> dict[str, float]:
        """The reward terms' weights of this run."""
        if self.rewards is not None:
            return dict(self.rewards)
        p = self.profile()
        return reward_weights(
            self.reward, self.distance_reward or p.distance_reward, self.gait_terms()
        )

    def gait_terms(self) -> dict[str, float]:
        """The reward terms this run adds to its preset: `gait_rewards`; else, with `rewards`
        given, those of its terms that no preset has; else the profile's."""
        if self.gait_rewards is not None:
            return dict(self.gait_rewards)
        if self.rewards is not None:
            return {term: w for term, w in self.rewards.items() if term not in PRESET_TERMS}
        return dict(self.profile().gait_rewards)

    def resolved(self) -> TrainConfig:
        """This configuration with every robot-dependent None filled from the profile (the
        balance height, which needs the tuned robot, stays None when the profile has none)."""
        p = self.profile()
        params = dict(self.schedule_params)
        schedule = self.schedule or p.schedule
        if schedule == "curriculum":
            params = {**p.curriculum, **params}
        balance_height, support_only = p.balance or (None, False)
        return replace(
            self,
            distance_reward=self.distance_reward or p.distance_reward,
            rewards=self.weights(),
            gait_rewards=self.gait_terms(),
            schedule=schedule,
            schedule_params=params,
            x0=tuple(p.x0 if self.x0 is None else self.x0),
            withdraw_steps=(
                max(1, int(p.withdraw * self.steps))
                if self.withdraw_steps is None
                else self.withdraw_steps
            ),
            refill=self._refill(p),
            mirror=p.mirror if self.mirror is None else self.mirror,
            warmup_steps=(
                round(p.warmup * self.steps) if self.warmup_steps is None else self.warmup_steps
            ),
            target_speed=p.target_speed if self.target_speed is None else self.target_speed,
            balance_height=balance_height if self.balance_height is None else self.balance_height,
            support_only=support_only if self.support_only is None else self.support_only,
            deadband=dict(p.deadband if self.deadband is None else self.deadband),
            env_kwargs=self.environment_arguments(),
            env_complete=True,
            ddpg=self._learner(p),
        )

    def _learner(self, p: RobotProfile) -> DDPGConfig:
        """`ddpg`; for a fine-tuned run, whose buffer starts with its policy's behaviour rather
        than random actions, with the profile's `fine_tune_learner` where `ddpg` has the
        profile's own `learner` settings."""
        if not self.init:
            return self.ddpg
        plain = default_learner(self.robot)
        tuned = {
            name: value
            for name, value in p.fine_tune_learner.items()
            if getattr(self.ddpg, name) == getattr(plain, name)
        }
        return replace(self.ddpg, warmup="policy", **tuned)

    def _refill(self, p: RobotProfile) -> int:
        """`refill`, else the profile's for the pelvis parent and 0 for the stepping guide."""
        if self.refill is not None:
            return self.refill
        # The guided transitions' next states are the robot's own physics under the action
        # stored, true of the unguided robot too, unlike the pelvis forces': the buffer stays.
        return 0 if self.parent == "stepping" else p.refill

    def environment_arguments(self) -> dict[str, Any]:
        """The environment's keyword arguments: the profile's under `env_kwargs`, or
        `env_kwargs` alone once complete. A run that starts from the stepping controller's
        clone, or is paid for imitating it, observes the controller's clock, without which
        no actor follows it (infant_3d.md, "Cloning the controller"), unless `env_kwargs`
        says otherwise."""
        if self.env_complete:
            return dict(self.env_kwargs)
        follows = self.init == TEACHER or self.imitation > 0.0
        clock = {"observe_step_phase": True} if follows else {}
        return {**self.profile().env_kwargs, **clock, **self.env_kwargs}

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        for name in ("schedule_params", "env_kwargs", "deadband", "gait_rewards"):
            data[name] = _plain(getattr(self, name))
        data["rewards"] = None if self.rewards is None else dict(self.rewards)
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrainConfig:
        """The configuration of a config.json; fields this version does not know (another
        version's, or a fork's) are left out, here and in `ddpg`."""
        values = _known(cls, data)
        ddpg = _known(DDPGConfig, values.get("ddpg", {}))
        if "hidden" in ddpg:
            ddpg["hidden"] = tuple(ddpg["hidden"])
        values["ddpg"] = DDPGConfig(**ddpg)
        if values.get("x0") is not None:
            values["x0"] = tuple(values["x0"])
        values["env_complete"] = True  # a run's: resolved when it was written
        return cls(**values)

    def updated(self, changes: Mapping[str, Any]) -> TrainConfig:
        """A copy with `changes` (field -> value; "ddpg.NAME" for the learner's fields)."""
        ddpg = {k.removeprefix("ddpg."): v for k, v in changes.items() if k.startswith("ddpg.")}
        top = {k: v for k, v in changes.items() if not k.startswith("ddpg.")}
        unknown = set(top) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"TrainConfig has no field(s) {', '.join(sorted(unknown))}")
        return replace(self, **top, ddpg=replace(top.get("ddpg", self.ddpg), **ddpg))


def _check_environment(p: RobotProfile, kwargs: Mapping[str, Any], mirrored: bool) -> None:
    """ValueError for keyword arguments that the robot's environment does not take (or not of
    their kind: a number where it takes one), or for a mirror that it cannot make."""
    env_class = gym.envs.registration.load_env_creator(p.entry_point)
    unknown = set(kwargs) - set(inspect.signature(env_class).parameters)
    if unknown:
        raise ValueError(
            f"{p.env_id} takes no argument {', '.join(sorted(unknown))} (see its docstring)"
        )
    check_numbers(kwargs, numeric_parameters(env_class), p.env_id)
    if mirrored and not hasattr(env_class, "mirror"):
        raise ValueError(
            f"{p.robot}'s environment has no left-right mirror maps, which mirrored "
            f"transitions and the mirror loss need"
        )


def _check_guide(p: RobotProfile, kwargs: Mapping[str, Any]) -> None:
    """GuideError where the stepping controller cannot guide: a robot without tuned stepping
    gains, or an environment not in the position action mode, whose servos it drives."""
    tuned = tuned_robots()
    if p.robot not in tuned:
        raise GuideError(
            f'parent "stepping" needs the stepping controller\'s gains, which {p.robot} has '
            f"not (robots with them: {', '.join(tuned)})"
        )
    mode = kwargs.get("action_mode", "torque")
    if mode != "position":
        raise GuideError(
            f'parent "stepping" drives position servos; this {p.robot} environment\'s action '
            f"mode is {mode!r} (--env action_mode=position)"
        )


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, tuple):
        return list(value)
    return value


def _known(cls: type, data: Mapping[str, Any]) -> dict[str, Any]:
    names = {f.name for f in fields(cls)}
    return {k: v for k, v in data.items() if k in names}


def make_env(
    config: TrainConfig, assistance: Assistance | None = None, **overrides: Any
) -> gym.Env:
    """The run's environment: its robot's, with its reward, automaton and environment
    arguments (over the profile's), helped by `assistance` (None: unassisted, as every
    evaluation is); `overrides` replace environment arguments (evaluation's start noise)."""
    kwargs = {**config.environment_arguments(), **overrides}
    return gym.make(
        config.profile().env_id,
        rewards=config.weights(),
        automaton=config.automaton,
        assistance=assistance,
        **kwargs,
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
