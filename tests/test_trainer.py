"""The trainer on tiny budgets: files, exact resume, checkpoint errors, run folders that
survive a mistaken train, evaluation."""

import csv
import json
import pickle
import shutil
from dataclasses import replace

import numpy as np
import pytest
import torch

import guidewalk
from rl.learning.config import TrainConfig, default_learner
from rl.learning.ddpg import DDPGConfig
from rl.learning.evaluation import evaluate_run
from rl.learning.experiment import ExperimentResumeError, run_experiment
from rl.learning.replay_log import ReplayLog
from rl.learning.run_dir import CheckpointError, RunDir, RunExistsError
from rl.learning.trainer import Trainer, train, train_seeds
from rl.profiles import PROFILES, NoProfileError
from robots.registry import ROBOTS

CHECKPOINT = RunDir.CHECKPOINT

TIMING = ("steps_per_s", "wall_time")


SMALL = DDPGConfig(hidden=(32, 32), learning_starts=200, batch_size=64)


def tiny(steps: int, robot: str = "compass", **overrides) -> TrainConfig:
    return TrainConfig(
        robot=robot,
        steps=steps,
        **{"eval_every": 300, "checkpoint_every": 600, "seed": 3, "ddpg": SMALL, **overrides},
    )


def rows(path):
    with open(path, newline="") as handle:
        return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(handle)]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    train(tiny(1200, schedule="linear"), out, progress=False)
    return out


def test_run_writes_curve_checkpoint_policy_and_tensorboard(finished):
    curve = rows(finished / "progress.csv")
    assert [int(r["step"]) for r in curve] == [300, 600, 900, 1200]
    assert {"step", "eval_return", "eval_distance", "assistance"} <= set(curve[0])
    assert all(r["eval_band_failed"].isdigit() for r in curve)  # the compass's band's criteria
    # linear decay over 80 % of 1200 steps: x = 1 - step / 960 per component
    assert float(curve[1]["assistance"]) == pytest.approx(2**0.5 * (1 - 600 / 960), rel=1e-9)
    assert float(curve[-1]["assistance"]) == 0.0
    assert (finished / CHECKPOINT).exists() and (finished / "policy.pt").exists()
    assert json.loads((finished / "config.json").read_text())["robot"] == "compass"
    assert any((finished / "tensorboard").iterdir())


@pytest.mark.parametrize("robot", ["compass", "infant-planar"])
def test_resumed_run_equals_uninterrupted(tmp_path, robot):
    whole, halves = tmp_path / "whole", tmp_path / "halves"
    config = tiny(1200, robot=robot, schedule="curriculum", warmup_steps=300)
    train(config, whole, progress=False)
    train(tiny(600, robot=robot, schedule="curriculum", warmup_steps=300), halves, progress=False)
    # the interrupted run was configured for 600 steps: resume it to the same total
    trainer = Trainer.resume(halves, steps=1200)
    assert trainer.step == 600
    trainer.run(progress=False)
    assert rows(halves / "progress.csv") == rows(whole / "progress.csv")


def test_evaluations_in_a_process_of_their_own_write_the_same_run(tmp_path):
    # an infant that stands (its actor held at the servos' rest: the best policy and
    # the candidates are kept), the curriculum's trials in the training process between
    config = tiny(
        600,
        robot="infant",
        schedule="curriculum",
        warmup_steps=300,
        eval_episodes=2,
        select_top=2,
        select_starts=2,
        ddpg=replace(SMALL, actor_start=10**6),
    )
    runs = {"here": False, "aside": True}
    for name, eval_process in runs.items():
        trainer = Trainer(config, tmp_path / name)
        with torch.no_grad():
            trainer.agent.actor.layers[-1].weight.zero_()
            trainer.agent.actor.layers[-1].bias.zero_()
        trainer.run(progress=False, eval_process=eval_process)
    here, aside = tmp_path / "here", tmp_path / "aside"
    assert rows(aside / "progress.csv") == rows(here / "progress.csv")
    assert {path.name for path in here.iterdir()} == {path.name for path in aside.iterdir()}
    for name in ("best_policy.pt", "selection.json", "schedule_log.json", "policy.pt"):
        assert (aside / name).read_bytes() == (here / name).read_bytes(), name
    kept = [torch.load(run / CHECKPOINT, weights_only=True)["candidates"] for run in (here, aside)]
    assert [c["step"] for c in kept[0]] == [c["step"] for c in kept[1]] == [600, 300]


def test_checkpoint_holds_only_tensors_and_plain_data(finished):
    state = torch.load(finished / CHECKPOINT, weights_only=True)  # runs no pickled code
    assert state["format"] == 3 and state["counters"]["step"] == 1200
    assert len(state["env"]["physics"]) > 4 and state["env"]["gait"]["stance"] in (0, 1)
    assert "buffer" not in state["agent"]


def test_each_checkpoint_writes_only_the_transitions_added_since_the_last(finished):
    replay = torch.load(finished / CHECKPOINT, weights_only=True)["replay"]
    assert (replay["pos"], replay["size"], replay["added"]) == (1200, 1200, 1200)
    segments = [(s["file"], s["first"], s["end"]) for s in replay["segments"]]
    assert segments == [("0-600.f32", 0, 600), ("600-1200.f32", 600, 1200)]
    # a compass transition: observation 4, action 2, reward 1, next observation 4, nonterminal 1
    sizes = sorted(path.stat().st_size for path in (finished / RunDir.REPLAY).iterdir())
    assert sizes == [600 * 12 * 4] * 2


class Killed(BaseException):
    """A run's end where it stands, as by kill -9: nothing after it runs."""


def _kill_at(monkeypatch, step: int, where: str) -> None:
    """Stop the run at its checkpoint of `step`, once its replay segment is written: "before"
    the checkpoint replaces the last one, or "after" that, before the segments it no longer
    needs are removed (a compass run without a clear adds a transition a step)."""
    if where == "before":
        owner, name, step_of = RunDir, "write_checkpoint", lambda state: state["counters"]["step"]
    else:
        owner, name, step_of = ReplayLog, "commit", lambda record: record["added"]
    original = getattr(owner, name)

    def killed(self, data):
        if step_of(data) == step:
            raise Killed
        return original(self, data)

    monkeypatch.setattr(owner, name, killed)


@pytest.mark.parametrize("where", ["before", "after"])
def test_a_run_killed_between_a_buffer_append_and_its_checkpoint_resumes_exactly(
    tmp_path, monkeypatch, where
):
    # 1000 transitions: the ring wraps at step 1000, between the checkpoints of 900 and 1200
    config = tiny(1500, eval_every=300, checkpoint_every=300, ddpg=replace(SMALL, buffer_size=1000))
    train(config, tmp_path / "whole", progress=False)
    with monkeypatch.context() as patch:
        _kill_at(patch, 1200, where)
        with pytest.raises(Killed):
            train(config, tmp_path / "killed", progress=False)
    resumed = Trainer.resume(tmp_path / "killed")
    assert resumed.step == (900 if where == "before" else 1200)
    resumed.run(progress=False)
    assert rows(tmp_path / "killed" / "progress.csv") == rows(tmp_path / "whole" / "progress.csv")
    ours, theirs = (Trainer.resume(tmp_path / name).agent.buffer for name in ("killed", "whole"))
    assert (
        (ours.pos, ours.size, ours.added)
        == (theirs.pos, theirs.size, theirs.added)
        == (
            500,
            1000,
            1500,
        )
    )
    for name in ours.FIELDS:
        np.testing.assert_array_equal(getattr(ours, name), getattr(theirs, name))
    # the segments that hold no transition of the buffer any more are gone
    kept = sorted(path.name for path in (tmp_path / "killed" / RunDir.REPLAY).iterdir())
    assert kept == ["1200-1500.f32", "300-600.f32", "600-900.f32", "900-1200.f32"]


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda data: data[:-4], "truncated or corrupted"),
        (lambda data: data[:100] + bytes([data[100] ^ 1]) + data[101:], "CRC-32"),
        (None, "is missing"),
    ],
)
def test_a_damaged_replay_segment_is_refused_in_one_line(
    tmp_path, finished, capsys, damage, message
):
    broken = tmp_path / "broken"
    shutil.copytree(finished, broken)
    segment = broken / RunDir.REPLAY / "600-1200.f32"
    if damage is None:
        segment.unlink()
    else:
        segment.write_bytes(damage(segment.read_bytes()))
    with pytest.raises(CheckpointError, match=message):
        Trainer.resume(broken)
    code = guidewalk.main(["train", "--out", str(broken), "--resume", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and str(segment) in err and len(err.strip().splitlines()) == 1


def test_old_pickled_checkpoint_is_refused_in_one_line(tmp_path, capsys):
    (tmp_path / "checkpoint.pkl").write_bytes(pickle.dumps({"format": 1}))
    code = guidewalk.main(["train", "--out", str(tmp_path), "--resume", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "format 1" in err and len(err.strip().splitlines()) == 1


def test_corrupted_checkpoint_is_a_clear_error(tmp_path, finished, capsys):
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / CHECKPOINT).write_bytes((finished / CHECKPOINT).read_bytes()[:1000])
    with pytest.raises(CheckpointError, match="corrupted or not a guidewalk checkpoint"):
        Trainer.resume(broken)
    torch.save({"format": 99}, broken / CHECKPOINT)
    with pytest.raises(CheckpointError, match="format 99"):
        Trainer.resume(broken)
    code = guidewalk.main(["train", "--out", str(broken), "--resume", "--no-progress"])
    assert code == 2 and "checkpoint format 99" in capsys.readouterr().err


def test_best_policy_is_kept_only_for_a_walk_without_a_fall(finished):
    curve = rows(finished / "progress.csv")
    standing = [r for r in curve if int(r["eval_fell"]) == 0]
    assert (finished / "best_policy.pt").exists() == bool(standing)
    if standing:
        best = max(float(r["eval_distance"]) for r in standing)
        result = evaluate_run(finished, episodes=1, best=True)
        assert result["policy"] == "best_policy.pt"
        assert result["distance_10s"] == pytest.approx(best, rel=1e-6, abs=1e-9)
    else:
        with pytest.raises(FileNotFoundError, match=r"best_policy\.pt"):
            evaluate_run(finished, episodes=1, best=True)


def _not_json(constant: str) -> None:
    raise ValueError(f"{constant} is not JSON")


def test_the_final_selection_keeps_the_candidate_that_holds_from_more_starts(tmp_path):
    config = tiny(300, robot="infant", select_top=2, select_starts=2)
    trainer = Trainer(config, tmp_path)
    last = trainer.agent.actor.layers[-1]
    states = {}
    for name, bias in (("stands", 0.0), ("falls", 1.0)):  # all servos at their rest or far off
        with torch.no_grad():
            last.weight.zero_()
            last.bias.fill_(bias)
        states[name] = trainer.agent.state_dict(include_buffer=False)
    # the faller was ranked first by a lucky iteration, the stander below it
    for step, (rank, name) in enumerate((((0.0, -6, 0.0), "stands"), ((1.0, 0, 3.0), "falls"))):
        trainer.agent.load_state_dict(states[name])
        trainer.step = 300 * (step + 1)
        trainer.candidates.offer(rank, trainer.step, trainer.agent.state_dict)
    trainer.candidates.offer((0.0, -7, 0.0), 900, trainer.agent.state_dict)  # below both
    assert [c["step"] for c in trainer.candidates.kept] == [600, 300]
    trainer.run_dir.write_config(trainer.config.to_dict())  # as a run writes it
    trainer.save_checkpoint()
    resumed = Trainer.resume(tmp_path).candidates.kept  # the checkpoint carries them
    assert [(c["step"], c["rank"]) for c in resumed] == [
        (600, (1.0, 0, 3.0)),
        (300, (0.0, -6, 0.0)),
    ]
    trainer.select_best()
    records = json.loads((tmp_path / "selection.json").read_text(), parse_constant=_not_json)
    assert [(r["step"], r["rank"] and r["rank"][0], r.get("chosen", False)) for r in records] == [
        (600, None, False),  # fell from both of the selection's starts
        (300, 0.0, True),
    ]
    again = evaluate_run(tmp_path, episodes=2, seed=config.seed + 20_000, best=True)
    assert again["falls"] == 0 and again["distance_10s"] == records[1]["distance_10s"]


def test_evaluate_reports_gait_metrics(finished, capsys):
    result = evaluate_run(finished, episodes=1)
    for key in (
        "distance_10s",
        "speed",
        "cadence",
        "step_length_ratio",
        "success_rate",
        "falls",
        "cycle_adherence",
        "cost_of_transport",
        "symmetry_index_length",
        "symmetry_index_time",
        "step_period_cv",
    ):
        assert key in result
    assert guidewalk.main(["evaluate", str(finished), "--episodes", "3", "--json"]) == 0
    three = json.loads(capsys.readouterr().out)
    episodes = three["per_episode"]
    assert three["episodes"] == len(episodes) == 3
    distances = [e["distance"] for e in episodes]
    assert np.median(distances) == pytest.approx(three["distance_10s"])
    assert sum(e["fell"] for e in episodes) == three["falls"]
    assert distances[0] == result["distance_10s"]  # the same first start
    assert len(set(distances)) == 3  # the compass's starts are perturbed too


def test_config_of_another_version_loads_without_its_unknown_fields(finished):
    data = json.loads((finished / "config.json").read_text())
    data["future_option"] = 1
    data["ddpg"]["action_l2"] = 1.0
    config = TrainConfig.from_dict(data)
    assert config == TrainConfig.from_dict(json.loads((finished / "config.json").read_text()))
    assert config.ddpg.hidden == (32, 32)


def test_buffer_is_emptied_once_the_help_is_gone(tmp_path):
    # linear withdrawal over 300 steps: x = 0 from the first iteration's end on
    trainer = Trainer(tiny(900, schedule="linear", withdraw_steps=300, refill=100), tmp_path)
    trainer.run(progress=False)
    assert trainer.buffer_emptied and trainer.agent.buffer.size == 600
    # updates: steps 200-300 (learning_starts 200), then from the 100th unassisted
    # transition on (steps 400-900)
    assert trainer.agent.n_updates == 101 + 501
    resumed = Trainer.resume(tmp_path)
    assert resumed.buffer_emptied and resumed.config.refill == 100


def test_train_command_passes_its_options(tmp_path, capsys):
    argv = ["train", "--steps", "300", "--eval-every", "300", "--net", "16,16", "--td3"]
    argv += ["--schedule", "linear", "--withdraw-steps", "200", "--refill", "50"]
    argv += ["--x0", "1,0.5", "--schedule-param", "decay_steps=400"]
    argv += ["--distance-reward", "progress", "--select-top", "2"]
    assert guidewalk.main([*argv, "--out", str(tmp_path), "--no-progress", "--json"]) == 0
    last = json.loads(capsys.readouterr().out)
    assert last["step"] == 300
    assert last["x"] == "0.25 0.125"  # x0 (1 - 300 / 400): not gone at 200
    config = json.loads((tmp_path / "config.json").read_text())
    assert (config["withdraw_steps"], config["refill"]) == (200, 50)
    assert config["x0"] == [1.0, 0.5] and config["schedule_params"] == {"decay_steps": 400}
    assert config["distance_reward"] == "progress" and config["select_top"] == 2
    assert config["ddpg"]["twin_critics"] and config["ddpg"]["policy_delay"] == 2
    assert config["ddpg"]["hidden"] == [16, 16]


def test_gait_terms_environment_and_noise_from_the_command_line(tmp_path, capsys):
    argv = ["train", "--robot", "infant", "--steps", "50", "--eval-every", "50", "--no-progress"]
    first, again = tmp_path / "first", tmp_path / "again"
    options = ["--gait-reward", "single=0.02", "--gait-reward", "swing=0"]
    options += ["--env", "saturation_angle=0.2", "--noise", "0.08"]
    assert guidewalk.main([*argv, *options, "--out", str(first)]) == 0
    config = json.loads((first / "config.json").read_text())
    # the profile's terms stay, swing is dropped, single is added to the preset
    expected = {"speed": 0.05, "step": 1.0, "flight": 0.1, "alive": 0.1, "width": 0.05}
    expected |= {"heading": 0.05, "single": 0.02}
    assert config["gait_rewards"] == expected
    assert config["rewards"] == {"or": 0.01, "jerk": 0.001, "fall": 10.0, **config["gait_rewards"]}
    assert config["env_kwargs"]["saturation_angle"] == 0.2
    assert config["env_kwargs"]["action_mode"] == "position"  # the profile's, kept
    assert config["ddpg"]["gaussian_sigma"] == 0.08
    rerun = ["train", "--config", str(first / "config.json"), "--gait-reward", "alive=0.2"]
    assert guidewalk.main([*rerun, "--out", str(again), "--no-progress"]) == 0
    assert json.loads((again / "config.json").read_text())["rewards"]["alive"] == 0.2
    for bad, message in (
        (["--gait-reward", "fall=3"], "--gait-reward fall: a gait term is one of alive"),
        (["--gait-reward", "alive=abc"], "reward weight 'alive' must be a number, got 'abc'"),
        (["--env", "saturaton_angle=0.1"], "Infant-v0 takes no argument saturaton_angle"),
    ):
        assert guidewalk.main([*argv, *bad, "--out", str(tmp_path / "bad")]) == 2
        assert message in capsys.readouterr().err and not (tmp_path / "bad").exists()


@pytest.mark.parametrize("option", [["--x0", "1"], ["--schedule-param", "decay_steps"]])
def test_train_command_rejects_malformed_options(option, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        guidewalk.main(["train", *option, "--out", str(tmp_path)])
    assert exit_.value.code == 2
    assert "expected" in capsys.readouterr().err


def test_the_profile_sets_the_help_and_the_options_override_it():
    infant = TrainConfig(robot="infant", steps=1000).resolved()
    assert (infant.schedule, infant.x0, infant.withdraw_steps) == ("linear", (0.0, 1.0), 200)
    planar = TrainConfig(robot="infant-planar", steps=500_000).resolved()
    assert (planar.schedule, planar.x0, planar.withdraw_steps) == ("linear", (1.0, 1.0), 50_000)
    assert TrainConfig(robot="compass", steps=100).resolved().schedule == "curriculum"
    given = TrainConfig(robot="infant", steps=100, schedule="constant", x0=(0.5, 0.0))
    assert (given.resolved().schedule, given.resolved().x0) == ("constant", (0.5, 0.0))
    with pytest.raises(ValueError, match="withdraw must lie in"):
        replace(PROFILES["compass"], withdraw=0.0)


def test_distance_reward_is_paid_as_the_robot_needs():
    harnack = {"or": 0.01, "jerk": 0.001, "fall": 10.0, "distance": 1.0}
    assert TrainConfig(robot="compass").weights() == {**harnack, "speed": 0.03}
    progress = {"or": 0.01, "jerk": 0.001, "fall": 10.0, "progress": 1.0, "speed": 0.03}
    terms = {"speed": 0.05, "step": 1.0, "swing": 0.5, "flight": 0.1, "symmetry": 1.0}
    gait = {"or": 0.01, "jerk": 0.001, "fall": 10.0, **terms}
    assert TrainConfig(robot="infant-planar").weights() == gait
    infant_final = TrainConfig(robot="infant-planar", distance_reward="final").weights()
    assert infant_final == {**harnack, **terms}
    assert TrainConfig(robot="compass", distance_reward="progress").weights() == progress


def test_the_profile_chooses_the_learner_and_the_options_override_it(tmp_path, capsys):
    assert TrainConfig(robot="compass").ddpg == DDPGConfig(hidden=(64, 64))
    planar = DDPGConfig(hidden=(64, 64), mirror_loss=1.0, mirror_loss_start=250_000)
    assert TrainConfig(robot="infant-planar").ddpg == planar
    infant = TrainConfig(robot="infant").ddpg
    assert infant == DDPGConfig(hidden=(64, 64), gaussian_sigma=0.05)
    td3 = default_learner("infant", td3=True, hidden=(16, 16))
    assert td3.twin_critics and td3.gaussian_sigma == 0.05 and td3.hidden == (16, 16)
    argv = ["train", "--robot", "infant-planar", "--steps", "100", "--eval-every", "100"]
    argv += ["--mirror-loss", "1", "--mirror-loss-start", "50"]
    assert guidewalk.main([*argv, "--out", str(tmp_path), "--no-progress", "--json"]) == 0
    ddpg = json.loads((tmp_path / "config.json").read_text())["ddpg"]
    assert (ddpg["mirror_loss"], ddpg["mirror_loss_start"]) == (1.0, 50)


def test_bad_configuration():
    with pytest.raises(ValueError, match="unknown reward"):
        tiny(100, reward="speed")
    with pytest.raises(ValueError, match="parent"):
        tiny(100, parent="grandparent")
    with pytest.raises(NoProfileError, match="unknown robot"):
        TrainConfig(robot="atlas")
    with pytest.raises(ValueError, match="withdraw_steps"):
        tiny(100, withdraw_steps=0)
    with pytest.raises(ValueError, match="refill"):
        tiny(100, refill=-1)
    with pytest.raises(ValueError, match="distance_reward"):
        tiny(100, distance_reward="halfway")


def test_compass_parent_is_the_environments_walkers(tmp_path):
    trainer = Trainer(tiny(300), tmp_path)
    assert trainer.mass == pytest.approx(2.0)  # Harnack's walker, not the registry's 20 kg
    assert trainer.parent.standing_height == pytest.approx(0.97) and trainer.parent.support_only
    curriculum = PROFILES["compass"].curriculum
    assert trainer.schedule.params["max_step_fraction"] == curriculum["max_step_fraction"]


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_train_into_a_finished_run_refuses_and_touches_nothing(finished, capsys):
    before = _snapshot(finished)
    code = guidewalk.main(["train", "--steps", "300", "--out", str(finished), "--no-progress"])
    assert code == 2 and "already holds a training run" in capsys.readouterr().err
    assert _snapshot(finished) == before
    with pytest.raises(RunExistsError):
        Trainer(tiny(300), finished)


def test_overwrite_replaces_the_run_whole(tmp_path):
    train(tiny(600, schedule="linear"), tmp_path, progress=False)
    train(tiny(300, schedule="linear"), tmp_path, progress=False, overwrite=True)
    assert [int(r["step"]) for r in rows(tmp_path / "progress.csv")] == [300]
    assert json.loads((tmp_path / "config.json").read_text())["steps"] == 300


def test_experiment_refuses_folders_that_hold_runs(tmp_path):
    train(tiny(300), tmp_path / "or" / "seed0", progress=False)
    with pytest.raises(RunExistsError):
        run_experiment(tiny(300), 1, tmp_path, models=("or",))


def test_experiment_resume_takes_in_a_models_runs_and_trains_the_rest(tmp_path):
    made = train_seeds(replace(tiny(300), reward="or", parent="none"), (0,), tmp_path / "or")
    before = (tmp_path / "or" / "seed0" / "policy.pt").read_bytes()
    summary = run_experiment(tiny(300), 1, tmp_path, models=("or", "for"), resume=True)
    assert (tmp_path / "or" / "seed0" / "policy.pt").read_bytes() == before  # not retrained
    assert made[0]["step"] == 300 and (tmp_path / "for" / "seed0" / "policy.pt").exists()
    assert summary["table"]["or"]["falls"]["n"] == 1
    with pytest.raises(ExperimentResumeError, match="differs in refill"):
        run_experiment(tiny(300, refill=123), 1, tmp_path, models=("or",), resume=True)
    grown = run_experiment(tiny(300), 2, tmp_path, models=("or",), resume=True)  # a 2nd seed
    assert (tmp_path / "or" / "seed0" / "policy.pt").read_bytes() == before
    assert json.loads((tmp_path / "or" / "seed1" / "config.json").read_text())["seed"] == 1
    assert grown["table"]["or"]["falls"]["n"] == 2
    with pytest.raises(ValueError, match="choose one"):
        run_experiment(tiny(300), 1, tmp_path, resume=True, overwrite=True)


def test_mirroring_a_robot_without_mirror_maps_is_refused_before_a_run_folder(tmp_path, capsys):
    for config in ({"mirror": True}, {"ddpg": DDPGConfig(mirror_loss=4.0)}):
        with pytest.raises(ValueError, match="compass's environment has no left-right mirror"):
            TrainConfig(robot="compass", **config)
    argv = ["train", "--mirror-loss", "4", "--out", str(tmp_path / "run")]
    assert guidewalk.main(argv) == 2 and "no left-right mirror" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_config_resolves_the_profile_so_old_runs_keep_their_settings():
    config = TrainConfig(robot="infant-planar", steps=1000).resolved()
    assert config.refill == PROFILES["infant-planar"].refill and config.warmup_steps == 200
    assert config.rewards == TrainConfig(robot="infant-planar").weights()
    assert config.resolved() == config
    assert TrainConfig.from_dict(config.to_dict()) == config


def test_a_runs_config_trains_again_with_flags_overriding(finished, tmp_path, capsys):
    argv = ["train", "--config", str(finished / "config.json"), "--steps", "300"]
    assert guidewalk.main([*argv, "--out", str(tmp_path), "--no-progress", "--json"]) == 0
    again = json.loads((tmp_path / "config.json").read_text())
    first = json.loads((finished / "config.json").read_text())
    assert again.pop("steps") == 300 and first.pop("steps") == 1200
    first.pop("withdraw_steps"), again.pop("withdraw_steps")  # resolved from each run's steps
    assert again == first


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_every_robot_trains_or_is_refused_in_one_line(
    robot, tmp_path, capsys, mimo_assets, monkeypatch
):
    monkeypatch.setenv("MIMO_ASSETS", str(mimo_assets))
    argv = ["train", "--robot", robot, "--steps", "200", "--eval-every", "100"]
    code = guidewalk.main([*argv, "--out", str(tmp_path / "run"), "--no-progress", "--json"])
    if robot in PROFILES:
        assert code == 0 and json.loads(capsys.readouterr().out)["step"] == 200
    else:
        err = capsys.readouterr().err
        assert code == 2 and "no learning profile" in err and len(err.strip().splitlines()) == 1


def test_a_run_keeps_its_environment_when_the_profile_changes():
    from rl.learning.config import make_env

    # a config.json written before the infant's profile chose servos at 50 Hz
    old = TrainConfig(robot="infant-planar").to_dict()
    old["env_kwargs"] = {"reset_noise_scale": 0.02}
    old.pop("env_complete")
    env = make_env(TrainConfig.from_dict(old)).unwrapped
    assert env.action_mode == "torque" and env.dt == pytest.approx(0.01)
    fresh = make_env(TrainConfig(robot="infant-planar")).unwrapped
    assert fresh.action_mode == "position" and fresh.dt == pytest.approx(0.02)
    assert TrainConfig(robot="infant-planar").resolved().env_kwargs["control_step"] == 0.02


def test_a_resume_on_other_library_versions_is_flagged_in_one_line(tmp_path, capsys, monkeypatch):
    import mujoco

    train(tiny(600), tmp_path, progress=False)
    path = tmp_path / RunDir.PROVENANCE
    (first,) = json.loads(path.read_text())
    assert first["step"] == 0 and first["versions"]["mujoco"] == mujoco.__version__
    assert first["commit"] is None or len(first["commit"].removesuffix("+dirty")) == 12
    first["versions"]["mujoco"] = "3.0.0"
    path.write_text(json.dumps([first]))
    code = guidewalk.main(["train", "--steps", "900", "--out", str(tmp_path), "--resume"])
    err = capsys.readouterr().err
    assert code == 0 and f"guidewalk: warning: {tmp_path} resumes at step 600" in err
    assert f"(mujoco 3.0.0 -> {mujoco.__version__})" in err
    assert [s["step"] for s in json.loads(path.read_text())] == [0, 600]
    # a finished, selected run "resumed" trains no further: no warning, no session, and its
    # final selection stands (a run that ended before its selection gets one)
    RunDir(tmp_path).write_selection([{"step": 900, "chosen": True}])

    def no_selection(trainer):
        raise AssertionError(f"selected again: {trainer.run_dir.path}")

    monkeypatch.setattr(Trainer, "select_best", no_selection)
    assert guidewalk.main(["train", "--steps", "900", "--out", str(tmp_path), "--resume"]) == 0
    assert "resumes at step" not in capsys.readouterr().err
    assert [s["step"] for s in json.loads(path.read_text())] == [0, 600]
    (tmp_path / RunDir.SELECTION).unlink()
    with pytest.raises(AssertionError, match="selected again"):
        guidewalk.main(["train", "--steps", "900", "--out", str(tmp_path), "--resume"])
    monkeypatch.undo()
    train(tiny(300), tmp_path, progress=False, overwrite=True)  # a new run: one session again
    assert len(json.loads(path.read_text())) == 1


def test_an_old_runs_added_terms_are_read_from_its_weights():
    # a config.json from before gait_rewards: the terms no preset has are the run's gait terms
    old = {"robot": "infant", "rewards": {"or": 0.01, "fall": 10.0, "alive": 0.1, "step": 1.0}}
    assert TrainConfig.from_dict(old).gait_terms() == {"alive": 0.1, "step": 1.0}
