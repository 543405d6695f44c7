"""The benchmarks' mechanics (their figures are measured by `guidewalk bench env` and
`guidewalk bench train`, not asserted here)."""

import sys
import tempfile

import mujoco
import numpy as np
import pytest

from rl.faces.bench import benchmark
from rl.faces.bench_train import benchmark_training


def test_env_benchmark_reports_both_rates_and_restores_mujoco():
    steps = (mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2)
    figures = benchmark("guidewalk/Compass-v0", steps=300, repeats=2)
    assert (mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2) == steps
    assert figures["frame_skip"] == 10.0
    assert figures["env_steps_per_s"] > 0 and figures["physics_steps_per_s"] > 0
    assert figures["overhead"] == pytest.approx(
        figures["physics_steps_per_s"] / figures["env_steps_per_s"]
    )
    assert figures["wrapper_overhead"] > 0  # gym.make's env against its unwrapped one


def test_env_benchmark_rejects_empty_runs():
    with pytest.raises(ValueError, match="at least 1"):
        benchmark("guidewalk/Compass-v0", steps=0)


def test_training_benchmark_reports_both_rates_and_leaves_no_sb3_logs(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3 puts a default log
    figures = benchmark_training("guidewalk/Compass-v0", (8, 8), steps=40, seeds=2)
    assert figures["steps_per_s"] > 0 and figures["sb3_steps_per_s"] > 0
    assert figures["ratio"] == pytest.approx(figures["steps_per_s"] / figures["sb3_steps_per_s"])
    assert 0 < figures["flop_share"] < 1
    batch = figures["batch"]
    assert batch["seeds"] == 2 and batch["peak_rss_mib"] > 0
    assert batch["ratio_to_single"] == pytest.approx(batch["steps_per_s"] / figures["steps_per_s"])
    # 2 buffers of 1e6 transitions: obs 4, action 2, reward 1, next obs 4, nonterminal 1
    assert batch["buffer_bytes"] == 2 * 1_000_000 * 12 * 4
    assert not list(tmp_path.glob("SB3-*"))


def test_bench_learn_runs_both_learners_on_the_same_seeds():
    from rl.faces.bench_learn import benchmark_learning
    from rl.learning.config import TrainConfig
    from rl.learning.ddpg import DDPGConfig

    config = TrainConfig(
        robot="compass",
        parent="none",
        steps=400,
        eval_every=200,
        ddpg=DDPGConfig(hidden=(16, 16), learning_starts=100, batch_size=32),
    )
    result = benchmark_learning(config, seeds=2)
    for learner in ("guidewalk", "sb3_td3"):
        per_seed = result[learner]["per_seed"]
        assert len(per_seed) == 2 and all(0.0 <= r["success_rate"] <= 1.0 for r in per_seed)
        distances = [r["distance"] for r in per_seed]
        assert result[learner]["median_distance"] == pytest.approx(np.median(distances))
    with pytest.raises(ValueError, match="seeds"):
        benchmark_learning(config, seeds=0)


def test_without_sbx_the_training_benchmark_says_so(monkeypatch):
    monkeypatch.setitem(sys.modules, "sbx", None)  # an import of it raises ImportError
    figures = benchmark_training("guidewalk/Compass-v0", (8, 8), steps=40)
    assert figures["sbx"].startswith("not installed") and "sbx_steps_per_s" not in figures


def test_sbx_is_timed_beside_both_when_installed():
    pytest.importorskip("sbx")
    figures = benchmark_training("guidewalk/Compass-v0", (8, 8), steps=40)
    assert figures["sbx_steps_per_s"] > 0
    assert figures["ratio_to_sbx"] == pytest.approx(
        figures["steps_per_s"] / figures["sbx_steps_per_s"]
    )
