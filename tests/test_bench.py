"""The environment benchmark's mechanics (its figures are measured by `guidewalk bench env`,
not asserted here)."""

import mujoco
import pytest

from rl.bench import benchmark


def test_env_benchmark_reports_both_rates_and_restores_mujoco():
    steps = (mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2)
    figures = benchmark("guidewalk/Compass-v0", steps=300, repeats=2)
    assert (mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2) == steps
    assert figures["frame_skip"] == 10.0
    assert figures["env_steps_per_s"] > 0 and figures["physics_steps_per_s"] > 0
    assert figures["overhead"] == pytest.approx(
        figures["physics_steps_per_s"] / figures["env_steps_per_s"]
    )


def test_env_benchmark_rejects_empty_runs():
    with pytest.raises(ValueError, match="at least 1"):
        benchmark("guidewalk/Compass-v0", steps=0)
