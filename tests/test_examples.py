"""Every example runs with --quick from a fresh folder and writes what its docstring says."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

WRITES = {
    "01_compass_limit_cycle.py": ["limit_cycle.png"],
    "02_automaton_validation.py": ["automaton.json"],
    "03_parent_pd_tuning.py": ["parent_loops.png"],
    "04_train_compass.py": [
        "p+or/policy.pt",
        "figures/learning_curve.png",
        "figures/assistance_schedule.png",
        "figures/orthant_timeline.png",
        "figures/phase_portrait.png",
    ],
    "05_four_models.py": ["experiment/table.md", "experiment/learning_curves.png"],
    "06_view_gait.py": ["gait.html", "gait_orthants.png", "gait_phase_portrait.png"],
    "07_example_robot_data.py": ["bolt_standing.html", "talos_legs_standing.html"],
    "08_stable_baselines3.py": ["td3_compass.zip", "sb3_log/progress.csv"],
}


def test_every_example_is_listed():
    assert sorted(path.name for path in EXAMPLES.glob("[0-9]*.py")) == sorted(WRITES)


@pytest.mark.parametrize("name", sorted(WRITES))
def test_example_runs_quick(name, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), "--quick"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    for written in WRITES[name]:
        path = tmp_path / "out" / written
        assert path.exists() and path.stat().st_size > 0, f"{name} did not write {written}"
