"""The shipped policies (rl/pretrained/): each walks as far as it was measured to from a few
starts, the commands take them by name without any training, a run ships as one, and a run
fine-tuned from one starts from its actor."""

import json
import shutil

import numpy as np
import pytest
import torch

import guidewalk
from rl.learning.config import TrainConfig
from rl.learning.evaluation import evaluate_run
from rl.learning.policy import Policy, read_networks
from rl.learning.pretrained import SHIPPED_FILES, pretrained, pretrained_names, ship
from rl.learning.run_dir import RunDir
from rl.learning.trainer import Trainer, train

MEASURED = {
    "compass/p+or": (6.650, 0),
    "infant-planar/g+or": (6.932, 0),
    "infant-planar/p+or": (2.935, 0),
    "infant/g+or": (5.538, 0),
    "mimo/g+or": (4.700, 0),
}
"""Each shipped policy's median distance (m) and falls from 3 starts when it was shipped
(`evaluate_run(pretrained(name), episodes=3, best=True)`, seed 0)."""


def test_every_shipped_policy_has_measured_figures():
    assert pretrained_names() == sorted(MEASURED)


@pytest.mark.parametrize("name", sorted(MEASURED))
def test_a_shipped_policy_walks_as_far_as_measured(name, request, monkeypatch):
    if name.startswith("mimo/"):  # MIMo's model is read from its assets (tests/conftest.py)
        monkeypatch.setenv("MIMO_ASSETS", str(request.getfixturevalue("mimo_assets")))
    result = evaluate_run(pretrained(name), episodes=3, best=True)
    distance, falls = MEASURED[name]
    assert result["distance"] == pytest.approx(distance, rel=0.05)
    assert result["falls"] == falls


def test_a_shipped_policy_is_small_and_holds_the_actor_alone():
    for name in pretrained_names():
        path = pretrained(name) / RunDir.BEST_POLICY
        assert path.stat().st_size < 100_000
        assert read_networks(path).critic is None


def test_the_commands_take_a_shipped_policy_by_name(tmp_path, capsys):
    name = "compass/p+or"
    assert guidewalk.main(["evaluate", "--pretrained", name, "--episodes", "3", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert (result["robot"], result["policy"]) == ("compass", RunDir.BEST_POLICY)
    assert result["distance"] == pytest.approx(MEASURED[name][0], rel=0.05)
    html = tmp_path / "gait.html"
    assert guidewalk.main(["view", "--pretrained", name, "--html", str(html), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["source"] == name
    assert html.stat().st_size > 100_000  # three.js inlined
    figures = ["figures", "--pretrained", name, "--out", str(tmp_path / "figures"), "--json"]
    assert guidewalk.main(figures) == 0
    written = json.loads(capsys.readouterr().out)
    assert {"learning_curve", "orthant_timeline", "phase_portrait"} <= set(written)
    assert guidewalk.main(["evaluate", "--pretrained", "compass/none"]) == 2
    assert "no shipped policy 'compass/none'; shipped: " in capsys.readouterr().err
    assert guidewalk.main(["evaluate"]) == 2
    assert "evaluate takes a run folder or --pretrained NAME" in capsys.readouterr().err


def test_a_run_ships_as_its_best_actor_and_its_files(tmp_path):
    run = tmp_path / "run"
    config = TrainConfig(steps=300, eval_every=300, seed=3)
    train(config, run, progress=False)
    shutil.copyfile(run / RunDir.POLICY, run / RunDir.BEST_POLICY)  # 300 steps: none kept
    shipped = ship(run, tmp_path / "compass" / "tiny")
    for name in SHIPPED_FILES:
        assert (shipped / name).read_bytes() == (run / name).read_bytes()
    obs = np.random.default_rng(0).standard_normal((20, 4)).astype(np.float32)
    expected = Policy.load(run / RunDir.BEST_POLICY).predict(obs)[0]
    np.testing.assert_array_equal(
        Policy.load(shipped / RunDir.BEST_POLICY).predict(obs)[0], expected
    )


def test_a_run_fine_tuned_from_a_shipped_policy_starts_from_its_actor(tmp_path):
    name = "compass/p+or"
    trainer = Trainer(TrainConfig(init=name, steps=300, eval_every=300), tmp_path)
    actor = read_networks(pretrained(name) / RunDir.BEST_POLICY).actor
    state = trainer.agent.actor.state_dict()
    assert all(torch.equal(state[k], actor[k]) for k in actor)
    assert trainer.config.init == name  # a shipped policy is recorded by its name
