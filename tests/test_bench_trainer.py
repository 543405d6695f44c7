"""`guidewalk bench trainer`'s mechanics and the trainer's timing hook (the figures themselves
are measured by the bench, not asserted here)."""

import json

import pytest
import torch

import guidewalk
from rl.faces.bench_trainer import SHARES, _learner
from rl.learning import timings as timings_module
from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPGConfig
from rl.learning.timings import PARTS, Timings
from rl.learning.trainer import Trainer

CHEAP = ["--schedule", "linear", "--select-top", "0", "--net", "16,16"]
"""No curriculum trials nor final selection: a few hundred steps take seconds."""


def test_a_part_inside_another_counts_for_itself_alone(monkeypatch):
    clock = iter([0.0, 1.0, 3.0, 6.0, 10.0, 15.0, 20.0, 21.0])
    monkeypatch.setattr(timings_module.time, "perf_counter", lambda: next(clock))
    timings = Timings()
    # the iteration from 0 to 15 s, the evaluation inside it from 1 to 10, the checkpoint 3 to 6
    with timings.part("iteration"), timings.part("evaluation"), timings.part("checkpoint"):
        pass
    with timings.part("env"):  # 20 .. 21 s
        pass
    expected = {"iteration": 1.0 + 5.0, "evaluation": 2.0 + 4.0, "checkpoint": 3.0, "env": 1.0}
    assert timings.seconds == {**dict.fromkeys(PARTS, 0.0), **expected}
    assert timings.calls == {**dict.fromkeys(PARTS, 0), **dict.fromkeys(expected, 1)}
    with pytest.raises(KeyError):
        timings.part("lunch")


def test_bench_trainer_prints_one_json_object_of_shares(capsys):
    argv = ["bench", "trainer", "--robot", "compass", "--steps", "300", *CHEAP, "--json"]
    assert guidewalk.main(argv) == 0
    out = capsys.readouterr().out
    assert len(out.strip().splitlines()) == 1
    result = json.loads(out)
    shares = result["shares"]
    assert list(shares) == list(SHARES)
    assert all(share >= 0.0 for share in shares.values())
    assert sum(shares.values()) == pytest.approx(1.0, abs=1e-6)
    # 300 of the default 20000 steps per checkpoint: intervals scaled by 0.015
    intervals = result["intervals"]
    assert (intervals["eval_every"], intervals["checkpoint_every"]) == (75, 300)
    assert (intervals["evaluations"], intervals["checkpoints"]) == (4, 1)
    # an evaluation every 5000 steps is 300 / 5000 of one per 300 steps, here 4
    assert intervals["weights"]["evaluation"] == pytest.approx(300 / 5000 / 4)
    assert intervals["weights"]["checkpoint"] == pytest.approx(300 / 20000)
    assert result["ratio"] == pytest.approx(
        result["trainer_steps_per_s"] / result["learner_steps_per_s"]
    )
    seconds = result["seconds"]
    assert seconds["update"] > 0 and seconds["env"] > 0 and seconds["checkpoint"] > 0


def test_bench_trainer_table_names_every_share(capsys):
    argv = ["bench", "trainer", "--robot", "compass", "--steps", "40", *CHEAP]
    assert guidewalk.main(argv) == 0
    table = capsys.readouterr().out
    assert all(f"\n{name} " in table for name in SHARES) and "ratio" in table


def test_the_bare_learner_starts_from_the_trainers_agent(tmp_path):
    # so that with --init both walk from the first step, their episodes as long
    config = TrainConfig(
        robot="compass", steps=40, schedule="linear", ddpg=DDPGConfig(hidden=(16, 16))
    )
    trainer = Trainer(config, tmp_path / "run")
    with torch.no_grad():
        for p in trainer.agent.actor.parameters():
            p.fill_(0.25)
    (agent,) = _learner([trainer]).agents
    assert agent.seed == trainer.config.seed and agent.config == trainer.config.ddpg
    ours, theirs = agent.state_dict(include_buffer=False), trainer.agent.state_dict(False)
    for name in ("actor", "critic", "actor_target"):
        assert all(torch.equal(ours[name][k], theirs[name][k]) for k in theirs[name])
    assert all(torch.equal(p, torch.full_like(p, 0.25)) for p in agent.actor.parameters())
