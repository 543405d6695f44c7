"""The four-model experiment on tiny budgets, on the local pool and on a local Ray instance."""

import json
import math

import numpy as np
import pytest

from rl.learning.ddpg import DDPGConfig
from rl.learning.experiment import (
    MODELS,
    best_so_far,
    confidence_interval,
    run_experiment,
    walking_record,
)
from rl.learning.trainer import TrainConfig

BASE = TrainConfig(
    robot="compass",
    steps=400,
    eval_every=200,
    checkpoint_every=400,
    schedule="linear",
    ddpg=DDPGConfig(hidden=(16, 16), learning_starts=100, batch_size=32),
)


def test_confidence_interval_matches_student_t():
    mean, half = confidence_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    # t(0.975, 4) = 2.776445; s = sqrt(2.5)
    assert mean == 3.0 and half == pytest.approx(2.776445 * math.sqrt(2.5) / math.sqrt(5), rel=1e-6)
    assert confidence_interval([7.0]) == (7.0, 0.0)
    assert all(np.isnan(confidence_interval([float("nan")])))


def test_walking_counts_only_evaluations_without_a_fall(tmp_path):
    progress = tmp_path / "progress.csv"
    progress.write_text(
        "step,eval_distance,eval_fell\n5000,8.0,1\n10000,4.0,0\n15000,7.7,0\n20000,9.0,1\n"
    )
    assert walking_record(progress, 7.65) == (15000.0, 7.7)
    steps, best = walking_record(progress, 8.0)
    assert math.isnan(steps) and best == 7.7
    steps, so_far = best_so_far(progress)
    assert steps.tolist() == [5000, 10000, 15000, 20000] and so_far.tolist() == [0, 4, 7.7, 7.7]


def test_local_experiment_writes_table_and_figure(tmp_path):
    summary = run_experiment(
        BASE, seeds=2, out=tmp_path, models=("p+or", "for"), workers=2, threshold=0.5
    )
    assert set(summary["table"]) == {"p+or", "for"}
    row = summary["table"]["p+or"]
    assert len(row["distance_10s"]) == 2 and 0 <= row["seeds_walking"] <= 2
    assert row["best_distance"][0] >= 0.0
    for name in ("table.csv", "table.md", "learning_curves.png", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert json.loads((tmp_path / "summary.json").read_text())["threshold"] == 0.5
    assert (tmp_path / "for" / "seed1" / "policy.pt").exists()


def test_ray_backend_on_a_local_instance(tmp_path):
    pytest.importorskip("ray")
    summary = run_experiment(BASE, seeds=1, out=tmp_path, models=("or",), backend="ray")
    assert 0.0 <= summary["table"]["or"]["falls"][0] <= 20.0  # of 20 perturbed starts


def test_bad_experiment_arguments(tmp_path):
    with pytest.raises(ValueError, match="unknown model"):
        run_experiment(BASE, 1, tmp_path, models=("p+speed",))
    with pytest.raises(ValueError, match="seeds"):
        run_experiment(BASE, 0, tmp_path)
    with pytest.raises(ValueError, match="backend"):
        run_experiment(BASE, 1, tmp_path, models=("or",), backend="slurm")
    assert set(MODELS) == {"p+or", "or", "p+for", "for"}
