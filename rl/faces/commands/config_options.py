"""The options that set fields of a run's `TrainConfig` and of its learner's `DDPGConfig`,
made from the fields themselves: an option's help is its field's docstring, the default it
shows is the field's (or the robot profile's), and its value is parsed as the field's
annotation says. `train`, `experiment` and `bench learn` add them; `configured` turns the
options given into the run's configuration."""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rl.faces.commands.config_fields import SourceField, source_fields
from rl.faces.commands.values import finite, name_value, numbers

if TYPE_CHECKING:
    from rl.learning.config import TrainConfig

__all__ = [
    "LEARNER_OPTIONS",
    "RUN_OPTIONS",
    "ConfigOption",
    "add_options",
    "configured",
    "option",
]

_LEARNING = Path(__file__).resolve().parents[2] / "learning"
_SOURCES = {
    "": (_LEARNING / "config.py", "TrainConfig"),
    "ddpg": (_LEARNING / "ddpg.py", "DDPGConfig"),
}
_PROFILE_CLAUSE = re.compile(
    r"[;,]? None (?:takes|is) the profile's[^.;(]*(?:\([^)]*\))?(?=[.;]|$)"
)
"""How a TrainConfig docstring says that None takes the profile's value: the option says it in
its default instead, since a user cannot give None."""


@dataclass(frozen=True)
class ConfigOption:
    """A command-line option that sets one configuration field."""

    flag: str
    field: str
    """The TrainConfig field, or "ddpg.NAME" for one of its learner's."""
    metavar: str | None = None
    choices: tuple[str, ...] | None = None
    names: Mapping[str, Any] | None = None
    """The words the option takes for the field's values, when they differ (its choices)."""
    usage: str = ""
    """How to write the value on the command line, after the docstring."""
    shown: str | None = None
    """The default as --help tells it, where the field's own does not say it."""

    @property
    def dest(self) -> str:
        return self.flag.lstrip("-").replace("-", "_")

    @property
    def source(self) -> SourceField:
        owner, _, name = self.field.rpartition(".")
        return source_fields(*_SOURCES[owner])[name]

    def add_to(self, parser: argparse.ArgumentParser, default: Any = None) -> None:
        """Add the option to `parser`. Its argparse default is `default`, None unless a command
        sets its own, so that an option given is told apart from one left to the config."""
        parser.add_argument(self.flag, default=default, help=self.help(default), **self._parsing())

    def _parsing(self) -> dict[str, Any]:
        """argparse's arguments that read the value as the field's annotation says."""
        kind = self.source.base_type
        if self.names is not None or self.choices is not None:
            return {"choices": self.choices or tuple(self.names), "metavar": self.metavar}
        if kind == "bool":
            return {"action": argparse.BooleanOptionalAction}
        if kind.startswith("Mapping["):
            return {"action": "append", "type": name_value, "metavar": self.metavar}
        if kind.startswith("tuple["):  # tuple[float, float] or tuple[int, ...]
            items = kind.removeprefix("tuple[").removesuffix("]").split(", ")
            count = None if items[-1] == "..." else len(items)
            parse = numbers(float if items[0] == "float" else int, count, self.metavar or kind)
            return {"type": parse, "metavar": self.metavar}
        types = {"int": int, "float": finite, "str": str}
        return {"type": types[kind], "metavar": self.metavar}

    def help(self, default: Any = None) -> str:
        """The field's docstring, how to write the value, and the default."""
        text = _PROFILE_CLAUSE.sub("", self.source.doc).replace("`", "")
        if self.names is not None:
            text += " " + ", ".join(f"{word}: {value}" for word, value in self.names.items())
        if self.usage:
            text += f" ({self.usage})"
        shown = self._shown_default(default)
        text += f" (default: {shown})" if shown else ""
        return text.replace("%", "%%")

    def value(self, given: Any) -> Any:
        """The field's value for the option's `given` value (repeated NAME=VALUE: a dict)."""
        if self.names is not None:
            return self.names[given]
        return dict(given) if self.source.base_type.startswith("Mapping[") else given

    def _shown_default(self, default: Any) -> str:
        source = self.source
        if default is not None:
            return _plain(default)
        if self.shown is not None:
            return self.shown
        if source.default is None:
            return "the robot's profile"
        if isinstance(source.default, dict):
            return ""  # a mapping's options add to it
        if self.names is not None:
            shown = next(word for word, value in self.names.items() if value == source.default)
        else:
            shown = _plain(source.default)
        if self.field.startswith("ddpg."):
            shown += _profiles_learner(self.field.removeprefix("ddpg."))
        return shown


def _plain(value: Any) -> str:
    """A default as the command line writes it: 64,64 for a tuple."""
    return ",".join(map(str, value)) if isinstance(value, tuple) else str(value)


def _profiles_learner(name: str) -> str:
    """The robots whose profiles replace the learner's default `name`, e.g. "; infant's
    profile: 0.05"."""
    from rl.profiles import PROFILES

    changed = [(robot, p.learner[name]) for robot, p in PROFILES.items() if name in p.learner]
    return "".join(f"; {robot}'s profile: {_plain(value)}" for robot, value in changed)


def _schedules() -> tuple[str, ...]:
    from controllers.schedules import SCHEDULES

    return tuple(SCHEDULES)


_TRAINER = (
    ConfigOption("--robot", "robot"),
    ConfigOption("--reward", "reward"),
    ConfigOption("--automaton", "automaton"),
    ConfigOption("--parent", "parent", choices=("tuned", "none", "stepping")),
    ConfigOption("--imitation", "imitation", metavar="W"),
    ConfigOption(
        "--schedule-param",
        "schedule_params",
        metavar="NAME=VALUE",
        usage="e.g. half_life=20000 or retain_threshold=0.7; repeatable",
    ),
    ConfigOption("--refill", "refill"),
    ConfigOption("--steps", "steps"),
    ConfigOption("--seed", "seed"),
    ConfigOption("--eval-every", "eval_every"),
    ConfigOption("--checkpoint-every", "checkpoint_every"),
    ConfigOption("--init", "init", metavar="RUN_OR_NAME", shown="random weights"),
)
"""The options of `train`'s other fields, which commands take one by one (`option`)."""
RUN_OPTIONS = (
    ConfigOption("--schedule", "schedule", choices=_schedules()),
    ConfigOption("--x0", "x0", metavar="BALANCE,PROPULSION"),
    ConfigOption(
        "--withdraw-steps", "withdraw_steps", shown="the robot's profile's share of --steps"
    ),
    ConfigOption("--distance-reward", "distance_reward", choices=("final", "progress", "none")),
    ConfigOption("--select-top", "select_top", metavar="K"),
    ConfigOption("--mirror", "mirror"),
    ConfigOption(
        "--deadband",
        "deadband",
        metavar="AXIS=VALUE",
        usage="e.g. roll=0.05 (rad) or height=0.03 (m); repeatable",
    ),
    ConfigOption(
        "--gait-reward",
        "gait_rewards",
        metavar="TERM=WEIGHT",
        usage="a term of rl.envs.reward_terms, e.g. alive=0.1, over the profile's terms; 0 drops "
        "one of them; repeatable",
    ),
    ConfigOption(
        "--env",
        "env_kwargs",
        metavar="NAME=VALUE",
        usage="e.g. saturation_angle=0.1, see the environment's docstring; repeatable",
    ),
)
"""The options of how a run trains that `train`, `experiment` and `bench learn` share."""
LEARNER_OPTIONS = (
    ConfigOption("--net", "ddpg.hidden", metavar="WIDTHS", usage="e.g. 400,300"),
    ConfigOption("--noise", "ddpg.gaussian_sigma", metavar="SIGMA"),
    ConfigOption("--learning-starts", "ddpg.learning_starts"),
    ConfigOption("--final-init", "ddpg.final_init", names={"lillicrap": 3e-3, "fan-in": None}),
    ConfigOption("--mirror-loss", "ddpg.mirror_loss", metavar="W"),
    ConfigOption("--mirror-loss-start", "ddpg.mirror_loss_start", metavar="STEPS"),
    ConfigOption("--actor-lr", "ddpg.actor_lr", metavar="LR"),
    ConfigOption("--actor-start", "ddpg.actor_start", metavar="UPDATES"),
    ConfigOption("--prior-loss", "ddpg.prior_loss", metavar="W"),
)
"""The learner's options (with --td3, `add_options`) of the same commands."""
_BY_FIELD = {o.field: o for o in (*_TRAINER, *RUN_OPTIONS, *LEARNER_OPTIONS)}


def option(field: str) -> ConfigOption:
    """The option that sets TrainConfig's `field`."""
    return _BY_FIELD[field]


def add_options(parser: argparse.ArgumentParser) -> None:
    """The options of how a run trains and learns (RUN_OPTIONS, LEARNER_OPTIONS and --td3)."""
    for each in (*RUN_OPTIONS, *LEARNER_OPTIONS):
        each.add_to(parser)
    parser.add_argument(
        "--td3",
        action="store_true",
        help="TD3's refinements: twin critics, target policy smoothing, delayed actor",
    )


def configured(
    args: argparse.Namespace,
    options: Iterable[ConfigOption],
    base: TrainConfig | None = None,
) -> TrainConfig:
    """`base` (None: TrainConfig's defaults for the robot that --robot gives) with the fields
    that the `options` given on the command line set, and --td3's.

    --gait-reward's terms are added to `base`'s (a weight of 0 drops one) and --env's
    arguments to `base`'s; every other option replaces its field."""
    if base is None:
        from rl.learning.config import TrainConfig

        robot = getattr(args, "robot", None)
        base = TrainConfig() if robot is None else TrainConfig(robot=robot)
    changes = {
        o.field: o.value(getattr(args, o.dest))
        for o in options
        if getattr(args, o.dest, None) is not None
    }
    if getattr(args, "td3", False):
        changes.update({f"ddpg.{name}": value for name, value in _td3_fields().items()})
    if "gait_rewards" in changes:
        changes["gait_rewards"] = _gait_terms(base, changes["gait_rewards"])
        changes["rewards"] = None  # the run's weights, made again from its preset and terms
    if "env_kwargs" in changes:
        changes["env_kwargs"] = {**base.env_kwargs, **changes["env_kwargs"]}
    return base.updated(changes)


def _gait_terms(base: TrainConfig, given: Mapping[str, Any]) -> dict[str, Any]:
    """`base`'s gait terms with the `given` ones over them, those of weight 0 dropped;
    ValueError for a term that is not a gait term."""
    from rl.envs.reward_terms import TERMS
    from rl.learning.config import PRESET_TERMS

    for term in given:
        if term in PRESET_TERMS or term not in TERMS:
            raise ValueError(
                f"--gait-reward {term}: a gait term is one of "
                f"{', '.join(t for t in TERMS if t not in PRESET_TERMS)} (the preset's terms "
                f"are set by --reward and --distance-reward)"
            )
    terms = {**base.gait_terms(), **given}
    return {term: weight for term, weight in terms.items() if weight != 0}


def _td3_fields() -> dict[str, Any]:
    """The learner fields that `DDPGConfig.td3` switches on."""
    from rl.learning.ddpg import DDPGConfig

    plain = asdict(DDPGConfig())
    return {name: value for name, value in asdict(DDPGConfig.td3()).items() if plain[name] != value}
