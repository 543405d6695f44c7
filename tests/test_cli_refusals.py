"""Refused commands end in one line and exit 2 and leave nothing behind: values that are not
finite numbers where the code needs one, a robot whose assets are missing, figures of a file
that is not a run."""

import math

import numpy as np
import pytest

import guidewalk
from controllers.schedules import make_schedule
from rl.learning.config import TrainConfig


def refused(capsys, argv):
    """Whether `guidewalk argv` ended in one line on stderr with exit 2, nothing on stdout."""
    code = guidewalk.main(argv)
    out, err = capsys.readouterr()
    return code == 2 and out == "" and err.count("\n") == 1 and err.startswith("guidewalk: error")


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--env", "reset_noise_scale=nan"], "reset_noise_scale must be a finite number"),
        (["--env", "reset_noise_scale=1e999"], "reset_noise_scale must be a finite number"),
        (["--env", "fall_height=low"], "fall_height must be a finite number, got 'low'"),
        (["--gait-reward", "speed=nan"], "reward weight 'speed' must be finite"),
        (["--gait-reward", "speed=1e999"], "reward weight 'speed' must be finite"),
        (["--schedule-param", "retain_threshold=nan"], "retain_threshold must be a finite"),
        (
            ["--schedule", "exponential", "--schedule-param", "half_life=inf"],
            "half_life must be a finite number",
        ),
        (
            ["--schedule", "linear", "--schedule-param", "decay_steps=1e999"],
            "decay_steps must be a finite number",
        ),
    ],
)
def test_a_value_that_is_not_a_finite_number_is_refused_in_one_line(
    option, message, tmp_path, capsys
):
    out = tmp_path / "run"
    argv = ["train", "--robot", "compass", *option, "--steps", "200", "--out", str(out)]
    code = guidewalk.main([*argv, "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and message in err
    assert not out.exists()


def test_the_python_api_refuses_the_same_values():
    with pytest.raises(ValueError, match="reset_noise_scale must be a finite number"):
        TrainConfig(env_kwargs={"reset_noise_scale": math.inf})
    with pytest.raises(ValueError, match="decay_steps must be a finite number, got nan"):
        make_schedule("linear", np.ones(2), decay_steps=math.nan)
    assert make_schedule("curriculum", np.ones(2), reference_return=None).reference_return is None


@pytest.mark.parametrize(
    "command",
    [
        ["train", "--no-progress"],
        ["train", "--seeds", "2", "--no-progress"],
        ["experiment", "--seeds", "1"],
    ],
)
def test_a_robot_that_cannot_be_built_leaves_no_run_folder(command, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MIMO_ASSETS", str(tmp_path / "nowhere"))
    out = tmp_path / "run"
    argv = [*command, "--robot", "mimo", "--steps", "200", "--out", str(out)]
    assert refused(capsys, argv)
    assert not out.exists()


def test_figures_of_a_file_that_is_not_a_run_make_no_folder(tmp_path, capsys):
    (tmp_path / "config.json").write_text("{}")
    out = tmp_path / "figures"
    assert refused(capsys, ["figures", str(tmp_path / "config.json"), "--out", str(out)])
    assert not out.exists()


def test_a_frame_rate_not_above_zero_is_refused_by_the_parser(tmp_path, capsys):
    video = tmp_path / "walk.gif"
    with pytest.raises(SystemExit) as exit_:
        guidewalk.main(
            ["view", "--controller", "infant-planar", "--video", str(video), "--fps", "0"]
        )
    assert exit_.value.code == 2
    assert "--fps: expected a number above 0, got '0'" in capsys.readouterr().err
    assert not video.exists()


def test_a_demo_of_no_steps_makes_no_folder(tmp_path, capsys):
    out = tmp_path / "demo"
    assert refused(capsys, ["demo", "--out", str(out), "--steps", "0"])
    assert not out.exists()
