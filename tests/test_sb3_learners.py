"""Stable-Baselines3's SAC and sb3-contrib's CrossQ as runs and experiment rows, beside SB3's
TD3 (`rl.learning.sb3_baseline`), on tiny budgets."""

import json
from dataclasses import replace

import numpy as np
import pytest
import torch

import guidewalk
from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPGConfig
from rl.learning.evaluation import evaluate_run
from rl.learning.experiment import EVALUATION_STARTS, run_experiment
from rl.learning.fine_tuning import InitMismatchError, find_init
from rl.learning.run_dir import CheckpointError, RunDir, SB3Policy
from rl.learning.sb3_baseline import ALGORITHMS, sb3_config, train_sb3
from rl.learning.trainer import Trainer

pytest.importorskip("stable_baselines3")

TINY = TrainConfig(
    robot="compass",
    steps=300,
    eval_every=150,
    eval_episodes=2,
    select_top=2,
    select_starts=2,
    ddpg=DDPGConfig(hidden=(16, 16)),
)
"""Past SAC's and CrossQ's 100 steps of warm-up, two evaluations of 2 starts each."""

NEW = [
    "sac",
    pytest.param(
        "crossq",
        marks=pytest.mark.skipif(
            not ALGORITHMS["crossq"].installed(),
            reason="CrossQ needs sb3-contrib: pip install sb3-contrib",
        ),
    ),
]


@pytest.fixture(scope="module", params=NEW)
def tiny_run(request, tmp_path_factory):
    """(algorithm, its run folder of `TINY`), trained once for the tests below."""
    out = tmp_path_factory.mktemp(request.param) / "run"
    train_sb3(TINY, out, request.param)
    return request.param, out


def test_td3_records_what_it_did_before_sac_and_crossq_joined():
    # a held sb3 run's config.json still matches, so that --resume evaluates it again
    before = DDPGConfig.td3(
        hidden=(16, 16),
        final_init=None,
        learning_starts=1000,
        batch_size=256,
        noise="gaussian",
        gaussian_sigma=0.1,
        torch_threads=TINY.ddpg.torch_threads,
    )
    assert sb3_config(TINY).ddpg == sb3_config(TINY, "td3").ddpg == before
    assert {a.learner for a in ALGORITHMS.values()} == set(RunDir.sb3_learners())
    assert RunDir.SB3_LEARNER == ALGORITHMS["td3"].learner == "sb3-td3"


def test_a_run_says_which_learner_trained_and_tells_its_settings_truly(tiny_run):
    algorithm, out = tiny_run
    spec = ALGORITHMS[algorithm]
    config = json.loads((out / RunDir.CONFIG).read_text())
    assert config["learner"] == f"sb3-{algorithm}" == spec.learner
    assert config["parent"] == "none" and not config["mirror"]
    assert config["ddpg"]["hidden"] == [16, 16] and config["ddpg"]["mirror_loss"] == 0
    provenance = json.loads((out / RunDir.PROVENANCE).read_text())
    assert provenance[0]["learner_library"] == {spec.package: spec.version()}
    assert (out / RunDir.SB3_POLICY).exists() and not (out / RunDir.POLICY).exists()
    assert [int(row["step"]) for row in RunDir(out).read_progress()] == [150, 300]
    # what config.json records is what the library trained with: its defaults but the widths
    model = SB3Policy(out / RunDir.SB3_POLICY, spec.learner).model
    assert type(model).__name__ == spec.name
    ddpg = config["ddpg"]
    assert model.learning_rate == ddpg["actor_lr"] == ddpg["critic_lr"]
    assert (model.batch_size, model.learning_starts) == (
        ddpg["batch_size"],
        ddpg["learning_starts"],
    )
    assert (model.tau, model.gamma) == (ddpg["tau"], ddpg["gamma"])
    assert model.buffer_size == ddpg["buffer_size"] and model.action_noise is None
    assert getattr(model, "policy_delay", 1) == ddpg["policy_delay"]
    widths = {m.out_features for m in model.policy.modules() if isinstance(m, torch.nn.Linear)}
    assert max(widths) == 16  # not the library's 256 (CrossQ's critics: 1024)


def test_evaluate_reads_the_run_as_any(tiny_run, capsys):
    _, out = tiny_run
    best = (out / RunDir.SB3_BEST_POLICY).exists()  # none kept if every evaluation fell
    argv = ["evaluate", str(out), "--episodes", "2", "--json", *(["--best"] if best else [])]
    assert guidewalk.main(argv) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["policy"] == ("best_policy.zip" if best else "policy.zip")
    assert result["parent"] == "none" and result["episodes"] == 2
    assert result["distance_10s"] == evaluate_run(out, 2, best=best)["distance_10s"]


def test_its_policy_acts_in_eval_mode(tiny_run):
    # CrossQ's batch renormalisation normalises a batch by its own statistics in train mode:
    # each observation's action would then depend on the others it is predicted with
    algorithm, out = tiny_run
    agent = SB3Policy(out / RunDir.SB3_POLICY, ALGORITHMS[algorithm].learner)
    before = {k: v.clone() for k, v in agent.model.policy.state_dict().items()}
    observations = np.random.default_rng(0).normal(size=(4, *agent.model.observation_space.shape))
    together, _ = agent.predict(observations.astype(np.float32))
    alone = [agent.predict(obs.astype(np.float32))[0] for obs in observations]
    np.testing.assert_allclose(together, np.stack(alone), rtol=1e-5, atol=1e-6)
    assert not agent.model.policy.training
    after = agent.model.policy.state_dict()  # and acting leaves the batch statistics as they are
    assert all(torch.equal(value, after[name]) for name, value in before.items())


def test_it_neither_resumes_nor_starts_a_fine_tuned_run(tiny_run):
    algorithm, out = tiny_run
    assert RunDir(out).is_sb3() and RunDir(out).learner() == f"sb3-{algorithm}"
    title = ALGORITHMS[algorithm].title
    with pytest.raises(CheckpointError, match=f"a run of {title}, .* does not resume"):
        Trainer.resume(out)
    with pytest.raises(InitMismatchError, match="Stable-Baselines3 run"):
        find_init(str(out))


def test_sac_is_an_experiment_row_whose_runs_read_as_any(tmp_path):
    summary = run_experiment(TINY, seeds=1, out=tmp_path, models=("sac",), threshold=0.5)
    row = summary["table"]["sac"]
    run = RunDir.seed_folder(tmp_path / "sac", 0)
    assert RunDir(run).learner() == "sb3-sac"
    assert [int(r["step"]) for r in RunDir(run).read_progress()] == [150, 300]
    best = (run / RunDir.SB3_BEST_POLICY).exists()
    figures = evaluate_run(run, EVALUATION_STARTS, best=best)
    assert row["distance_10s"]["median"] == pytest.approx(figures["distance_10s"], rel=1e-12)
    assert row["falls"]["median"] == figures["falls"] and row["falls"]["n"] == 1
    assert "| sac | " in (tmp_path / "table.md").read_text()
    # resumed, the finished run is evaluated again, not retrained; a run of another learner in
    # its folder is refused
    again = run_experiment(TINY, 1, tmp_path, models=("sac",), threshold=0.5, resume=True)
    assert again["table"]["sac"]["distance_10s"] == row["distance_10s"]
    assert len(RunDir(run).read_progress()) == 2
    config = json.loads((run / RunDir.CONFIG).read_text())
    (run / RunDir.CONFIG).write_text(json.dumps({**config, "learner": "sb3-td3"}))
    with pytest.raises(ValueError, match=r"another learner \(sb3-td3, not sb3-sac\)"):
        run_experiment(TINY, 1, tmp_path, models=("sac",), resume=True)


def test_crossq_without_sb3_contrib_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    missing = replace(ALGORITHMS["crossq"], module="sb3_contrib_not_installed")
    monkeypatch.setitem(ALGORITHMS, "crossq", missing)
    out = tmp_path / "experiment"
    argv = ["experiment", "--robot", "compass", "--models", "or,crossq", "--seeds", "1"]
    assert guidewalk.main([*argv, "--steps", "300", "--out", str(out)]) == 2
    stdout, err = capsys.readouterr()
    assert stdout == "" and err.count("\n") == 1 and "pip install sb3-contrib" in err
    assert not out.exists()  # refused before anything trained
    with pytest.raises(ValueError, match="CrossQ needs sb3-contrib: pip install sb3-contrib"):
        train_sb3(TINY, tmp_path / "run", "crossq")
    assert not (tmp_path / "run").exists()
