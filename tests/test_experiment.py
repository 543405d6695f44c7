"""The four-model experiment on tiny budgets, on the local pool and on a local Ray instance."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from rl.learning.baselines import stepping_env, stepping_rollouts
from rl.learning.ddpg import DDPGConfig
from rl.learning.evaluation import evaluate_run
from rl.learning.experiment import (
    CONTROLLER,
    EVALUATION_STARTS,
    MODELS,
    PAPER_MODELS,
    TABLE_METRICS,
    ExperimentJobsError,
    ExperimentResumeError,
    LearningCurve,
    _held,
    controller_summary,
    run_experiment,
    summarise_experiment,
)
from rl.learning.run_dir import CheckpointError, RunDir
from rl.learning.seed_stats import describe, mann_whitney
from rl.learning.trainer import TrainConfig, Trainer

BASE = TrainConfig(
    robot="compass",
    steps=400,
    eval_every=200,
    checkpoint_every=400,
    schedule="linear",
    ddpg=DDPGConfig(hidden=(16, 16), learning_starts=100, batch_size=32),
)


def test_describe_gives_median_quartiles_and_a_bootstrap_interval():
    d = describe([1.0, 2.0, 3.0, 4.0, 5.0, float("nan")])
    assert (d["median"], d["q25"], d["q75"], d["n"]) == (3.0, 2.0, 4.0, 5)
    # the median of 5 resampled seeds lies between the 2nd and 4th values 95 % of the time
    assert 1.0 <= d["ci_low"] <= 2.0 and 4.0 <= d["ci_high"] <= 5.0
    assert describe([7.0])["ci_low"] == describe([7.0])["ci_high"] == 7.0
    assert describe([float("nan")])["n"] == 0


def test_mann_whitney_matches_the_exact_distribution():
    # U = 0 for fully separated samples of 3 and 3: exact two-sided p = 2 / C(6, 3) = 0.1
    assert mann_whitney([1.0, 2.0, 3.0], [4.0, 5.0, 6.0], nan_as=0.0) == pytest.approx(0.1)
    # a seed that never walked counts as the stated value, here the slowest
    p = mann_whitney([1.0, 2.0, float("nan")], [3.0, 4.0, 5.0], nan_as=10.0)
    assert p == pytest.approx(mann_whitney([1.0, 2.0, 10.0], [3.0, 4.0, 5.0], nan_as=0.0))
    assert math.isnan(mann_whitney([1.0], [1.0], nan_as=0.0))


def test_walking_counts_only_evaluations_without_a_fall(tmp_path):
    progress = tmp_path / "progress.csv"
    progress.write_text(
        "step,eval_distance,eval_fell\n5000,8.0,1\n10000,4.0,0\n15000,7.7,0\n20000,9.0,1\n"
    )
    log = LearningCurve.read(progress)
    assert log.walking_record(7.65) == (15000.0, 7.7)
    steps, best = log.walking_record(8.0)
    assert math.isnan(steps) and best == 7.7
    assert math.isnan(log.first_in_band())  # a log from before the band column
    steps, so_far = log.best_so_far()
    assert steps.tolist() == [5000, 10000, 15000, 20000] and so_far.tolist() == [0, 4, 7.7, 7.7]


def test_the_table_counts_the_seeds_in_the_band_and_when_they_reached_it(tmp_path):
    metrics = dict.fromkeys(TABLE_METRICS, 1.0)
    results = {("or", seed): {**metrics, "in_band": seed != 1} for seed in range(3)}
    logs = {  # criteria failed per evaluation; seed 2's run is from before the column
        0: "step,eval_distance,eval_fell,eval_band_failed\n5000,8.0,0,2\n10000,8.0,0,0\n",
        1: "step,eval_distance,eval_fell,eval_band_failed\n5000,8.0,0,1\n10000,8.0,0,1\n",
        2: "step,eval_distance,eval_fell\n5000,8.0,0\n10000,8.0,0\n",
    }
    for seed, log in logs.items():
        folder = tmp_path / "or" / f"seed{seed}"
        folder.mkdir(parents=True)
        (folder / "progress.csv").write_text(log)
    summary = summarise_experiment(tmp_path, ["or"], 3, "compass", None, results)
    row = summary["table"]["or"]
    assert row["seeds_in_band"] == 2 and row["seeds_reaching_band"] == 1
    assert row["steps_to_band"]["median"] == 10000 and row["steps_to_band"]["n"] == 1
    assert "| or | 3 | 2 of 3 |" in (tmp_path / "table.md").read_text()


def test_models_whose_seeds_all_fell_alike_are_tied_not_tested(tmp_path):
    metrics = dict.fromkeys(TABLE_METRICS, 1.0)
    models = ("p+or", "or", "for")
    results = {(m, seed): {**metrics, "in_band": False} for m in models for seed in range(3)}
    for model in models:
        for seed in range(3):
            folder = tmp_path / model / f"seed{seed}"
            folder.mkdir(parents=True)
            walks = model == "for" and seed > 0  # two seeds walk: U = 1.5, scipy p 0.19
            log = f"step,eval_distance,eval_fell\n5000,0.1,1\n10000,{3.5 if walks else 0.1},"
            (folder / "progress.csv").write_text(log + ("0\n" if walks else "1\n"))
    summarise_experiment(tmp_path, list(models), 3, "compass", 3.0, results)
    rows = (tmp_path / "table.md").read_text().splitlines()
    assert next(line for line in rows if line.startswith("| or |")).endswith("| tied / tied |")
    assert next(line for line in rows if line.startswith("| for |")).endswith("| 0.19 / 0.19 |")


def test_the_table_ends_with_the_controllers_row_from_the_models_starts(tmp_path):
    assert controller_summary(BASE) is None  # the compass has no stepping gains
    planar = TrainConfig(robot="infant-planar")
    controller = controller_summary(planar)
    env = stepping_env("infant-planar")  # `guidewalk baseline`'s walks: the same 20 starts
    assert controller == stepping_rollouts(env, episodes=EVALUATION_STARTS, seed=0)
    metrics = dict.fromkeys(TABLE_METRICS, 1.0)
    results = {("g+or", seed): {**metrics, "in_band": True} for seed in range(2)}
    for seed in range(2):
        folder = tmp_path / "g+or" / f"seed{seed}"
        folder.mkdir(parents=True)
        (folder / "progress.csv").write_text("step,eval_distance,eval_fell\n5000,3.0,0\n")
    summary = summarise_experiment(
        tmp_path, ["g+or"], 2, "infant-planar", None, results, controller
    )
    row = summary[CONTROLLER]
    assert row["distance_10s"] == controller["distance_10s"] > 3.0
    assert row["in_band"] == controller["in_band"]
    table = (tmp_path / "table.md").read_text().splitlines()
    ours = next(line for line in table if line.startswith(f"| {CONTROLLER} |"))
    verdict = "in band" if row["in_band"] else "fails"
    assert ours.startswith(f"| {CONTROLLER} | - | {verdict}")
    assert f"| {controller['distance_10s']:.3g} |" in ours
    csv_rows = (tmp_path / "table.csv").read_text().splitlines()
    assert csv_rows[-1].startswith(f"{CONTROLLER},,{int(row['in_band'])},")
    pushed = controller_summary(planar, push=2.0)
    expected = stepping_rollouts(env, episodes=EVALUATION_STARTS, seed=0, push=2.0)
    assert pushed["pushed_success_rate"] == expected["success_rate"] < controller["success_rate"]
    assert pushed["pushed_in_band"] == float(expected.get("in_band", False))


def test_a_held_run_from_the_controller_s_clone_is_taken_in_with_its_gains_record(tmp_path):
    # a g+or run records its gains' SHA-256 as it starts; the experiment's config has none
    base = replace(BASE, robot="infant-planar")
    config = replace(base, **MODELS["g+or"])
    folder = RunDir(RunDir.seed_folder(tmp_path / "g+or", 0))
    folder.path.mkdir(parents=True)
    folder.write_config(replace(config, seed=0, init_sha256="ab" * 32).resolved().to_dict())
    assert _held(config, (0, 1), tmp_path / "g+or") == (0,)
    folder.write_config(replace(config, seed=0, eval_every=250).resolved().to_dict())
    with pytest.raises(ExperimentResumeError, match="eval_every"):
        _held(config, (0,), tmp_path / "g+or")


def test_local_experiment_writes_table_and_figure(tmp_path):
    summary = run_experiment(
        BASE, seeds=2, out=tmp_path, models=("p+or", "for"), workers=2, threshold=0.5
    )
    assert set(summary["table"]) == {"p+or", "for"}
    row = summary["table"]["p+or"]
    assert row["distance_10s"]["n"] == 2 and 0 <= row["seeds_walking"] <= 2
    assert row["best_distance"]["median"] >= 0.0
    row_for = summary["table"]["for"]
    assert set(row_for["u_test_p"]) == {"steps_to_walk", "best_distance"}
    for name in ("table.csv", "table.md", "learning_curves.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert json.loads((tmp_path / "summary.json").read_text())["threshold"] == 0.5
    assert (tmp_path / "for" / "seed1" / "policy.pt").exists()
    # each run is judged from `guidewalk evaluate DIR --best`'s starts: the table's figures
    distances = []
    for seed in (0, 1):
        run = tmp_path / "for" / f"seed{seed}"
        distances.append(evaluate_run(run, best=(run / "best_policy.pt").exists())["distance_10s"])
    assert row_for["distance_10s"]["median"] == pytest.approx(np.median(distances), rel=1e-12)


def test_a_resume_with_a_push_judges_the_held_runs_again_pushed(tmp_path):
    run_experiment(BASE, seeds=1, out=tmp_path, models=("for",), threshold=0.5)
    assert "pushed" not in (tmp_path / "table.md").read_text()
    summary = run_experiment(
        BASE, 1, tmp_path, models=("for",), threshold=0.5, resume=True, push=1.0
    )
    row, run = summary["table"]["for"], tmp_path / "for" / "seed0"
    pushed = evaluate_run(run, best=(run / "best_policy.pt").exists(), push=1.0)
    assert row["pushed_success_rate"]["median"] == pushed["success_rate"]
    assert row["seeds_in_band_pushed"] == int(bool(pushed.get("in_band")))
    assert (
        f"| for | {row['seeds_walking']} | 0 of 1 (pushed: 0) |"
        in (tmp_path / "table.md").read_text()
    )
    header = (tmp_path / "table.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == ["model", "seeds_walking", "seeds_in_band", "seeds_in_band_pushed"]
    assert header[-7] == "pushed_success_rate_median"


def test_a_failed_job_is_named_after_the_others_finish(tmp_path):
    run_experiment(BASE, seeds=1, out=tmp_path, models=("for",), threshold=0.5)
    (tmp_path / "for" / "seed0" / "checkpoint.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ExperimentJobsError, match=r"^1 of 2 jobs failed \(for seed 0: Checkp"):
        run_experiment(
            BASE, 1, tmp_path, models=("for", "p+or"), workers=1, threshold=0.5, resume=True
        )
    # the job after the failed one trained and kept its run, which a resume now only evaluates
    assert (tmp_path / "p+or" / "seed0" / "policy.pt").exists()


def test_sb3_is_a_fifth_row_whose_runs_read_as_any(tmp_path):
    pytest.importorskip("stable_baselines3")
    base = replace(BASE, steps=1200, eval_every=400)  # past SB3's 1000 steps of warm-up
    models = ("p+or", "sb3")
    summary = run_experiment(base, seeds=2, out=tmp_path, models=models, threshold=0.5)
    row = summary["table"]["sb3"]
    assert set(row["u_test_p"]) == {"steps_to_walk", "best_distance"}
    run = tmp_path / "sb3" / "seed1"
    assert (run / "policy.zip").exists() and not (run / "policy.pt").exists()
    config = json.loads((run / "config.json").read_text())
    assert config["parent"] == "none" and config["learner"] == "sb3-td3"
    # it records SB3's learner, not guidewalk's: no mirrored transitions, no mirror loss
    assert not config["mirror"] and config["ddpg"]["mirror_loss"] == 0
    assert config["ddpg"]["twin_critics"] and config["ddpg"]["learning_starts"] == 1000
    steps = [int(row["step"]) for row in RunDir(run).read_progress()]
    assert steps == [400, 800, 1200]  # the trainer's evaluations, at its steps
    distances = []
    for seed in (0, 1):
        run = tmp_path / "sb3" / f"seed{seed}"
        distances.append(evaluate_run(run, best=(run / "best_policy.zip").exists())["distance_10s"])
    assert row["distance_10s"]["median"] == pytest.approx(np.median(distances), rel=1e-12)
    # resumed, finished SB3 runs are evaluated again, not retrained; an unfinished one is refused
    again = run_experiment(base, 2, tmp_path, models=models, threshold=0.5, resume=True)
    assert again["table"]["sb3"]["distance_10s"] == row["distance_10s"]
    assert len(RunDir(run).read_progress()) == 3
    with pytest.raises(CheckpointError, match="does not resume"):
        Trainer.resume(run)
    (run / "policy.zip").unlink()
    with pytest.raises(ExperimentResumeError, match="unfinished SB3 run"):
        run_experiment(base, 2, tmp_path, models=models, resume=True)


def test_ray_backend_on_a_local_instance(tmp_path):
    pytest.importorskip("ray")
    summary = run_experiment(BASE, seeds=1, out=tmp_path, models=("or",), backend="ray")
    assert 0.0 <= summary["table"]["or"]["falls"]["median"] <= 20.0  # of 20 perturbed starts


def test_bad_experiment_arguments(tmp_path):
    with pytest.raises(ValueError, match="unknown model"):
        run_experiment(BASE, 1, tmp_path, models=("p+speed",))
    with pytest.raises(ValueError, match="seeds"):
        run_experiment(BASE, 0, tmp_path)
    with pytest.raises(ValueError, match="backend"):
        run_experiment(BASE, 1, tmp_path, models=("or",), backend="slurm")
    assert set(MODELS) == {*PAPER_MODELS, "g+or", "gb+or", "gi+or"} and PAPER_MODELS == (
        "p+or",
        "or",
        "p+for",
        "for",
    )
