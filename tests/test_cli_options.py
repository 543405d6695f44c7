"""The learner and trainer options, made from TrainConfig's and DDPGConfig's fields."""

import argparse
import json
from dataclasses import MISSING, fields

import pytest

import guidewalk
from rl.faces.commands import config_options, train
from rl.faces.commands.config_fields import source_fields
from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPGConfig
from rl.profiles import PROFILES


@pytest.mark.parametrize("cls", [TrainConfig, DDPGConfig])
def test_the_source_gives_the_fields_and_their_defaults(cls):
    path, name = config_options._SOURCES["" if cls is TrainConfig else "ddpg"]
    read = source_fields(path, name)
    assert list(read) == [f.name for f in fields(cls)]
    for f in fields(cls):
        default = f.default if f.default_factory is MISSING else f.default_factory()
        assert read[f.name].default == default, f.name


def parse(*argv):
    return guidewalk.build_parser().parse_args(["train", *argv, "--out", "unused"])


def help_of(flag):
    """`train`'s help of option `flag`, its default filled in as --help shows it."""
    commands = next(
        a for a in guidewalk.build_parser()._actions if isinstance(a, argparse._SubParsersAction)
    )
    action = next(a for a in commands.choices["train"]._actions if flag in a.option_strings)
    return action.help % {"default": action.default}


def test_an_options_help_is_its_fields_docstring_with_the_default():
    assert help_of("--steps") == "Environment steps of training. (default: 100000)"
    refill = help_of("--refill")
    assert refill.startswith("When the help first reaches x = 0, empty the replay buffer")
    assert refill.endswith("0 keeps the buffer. (default: the robot's profile)")
    assert "1 % of x0. The curriculum" in help_of("--withdraw-steps")
    assert help_of("--net").endswith("(default: 64,64)")
    profiles = "".join(
        f"; {robot}'s profile: {p.learner['gaussian_sigma']}"
        for robot, p in PROFILES.items()
        if "gaussian_sigma" in p.learner
    )
    assert help_of("--noise").endswith(f"(default: 0.1{profiles})")
    assert help_of("--final-init").endswith("lillicrap: 0.003, fan-in: None (default: lillicrap)")
    for option in (*config_options.RUN_OPTIONS, *config_options.LEARNER_OPTIONS):
        assert "None takes" not in help_of(option.flag) and "`" not in help_of(option.flag)


@pytest.mark.parametrize("robot", sorted(PROFILES))
def test_train_trains_each_robot_with_its_profiles_learner(robot):
    config = train.train_config(parse("--robot", robot))
    assert config == TrainConfig(robot=robot)
    assert config.ddpg == DDPGConfig(**PROFILES[robot].learner)
    assert config.ddpg.hidden == (64, 64) == DDPGConfig().hidden


def test_the_options_parse_as_their_fields_annotations_say():
    args = parse("--robot", "infant", "--net", "16,8", "--x0", "1,0.5", "--no-mirror")
    config = train.train_config(args)
    assert config.ddpg.hidden == (16, 8) and config.x0 == (1.0, 0.5) and config.mirror is False
    assert train.train_config(parse("--final-init", "fan-in")).ddpg.final_init is None
    td3 = train.train_config(parse("--td3", "--noise", "0.3")).ddpg
    assert td3 == DDPGConfig.td3(gaussian_sigma=0.3)


def test_a_saved_config_loads_and_the_options_given_override_its_fields(tmp_path):
    saved = TrainConfig(robot="infant", steps=700, ddpg=DDPGConfig(hidden=(8, 8))).resolved()
    data = saved.to_dict()
    (tmp_path / "config.json").write_text(json.dumps(data))
    args = parse("--config", str(tmp_path / "config.json"), "--noise", "0.2", "--seed", "3")
    config = train.train_config(args)
    assert config.seed == 3 and config.ddpg.gaussian_sigma == 0.2
    assert config.ddpg.hidden == (8, 8) and config.steps == 700  # the saved run's
    del data["ddpg"]["hidden"]  # a config.json from before hidden was written
    assert TrainConfig.from_dict(data).ddpg.hidden == (64, 64)
