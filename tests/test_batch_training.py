"""Seeds trained together (`run_batch`, `train --seeds`): a batch of one is the solo run, bit for
bit; each seed of a batch is its solo run; a batch resumes exactly; seed lists."""

import csv
import json

import pytest
import torch

import guidewalk
from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPGConfig
from rl.learning.run_dir import RunDir, RunExistsError
from rl.learning.trainer import SeedListError, parse_seeds, train, train_seeds

TIMING = ("steps_per_s", "wall_time")


def tiny(steps: int, **overrides) -> TrainConfig:
    return TrainConfig(
        robot="compass",
        steps=steps,
        eval_every=300,
        checkpoint_every=600,
        ddpg=DDPGConfig(hidden=(32, 32), learning_starts=200, batch_size=64),
        **{"seed": 3, **overrides},
    )


def rows(folder):
    with open(folder / RunDir.PROGRESS, newline="") as handle:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(handle)]


def tensors(state) -> list[torch.Tensor]:
    if isinstance(state, torch.Tensor):
        return [state]
    if isinstance(state, dict):
        return [t for key, v in state.items() if key != "wall_time" for t in tensors(v)]
    if isinstance(state, list | tuple):
        return [t for v in state for t in tensors(v)]
    return []


def test_a_batch_of_one_is_the_solo_run_bit_for_bit(tmp_path):
    config = tiny(1500, schedule="curriculum", warmup_steps=300)
    train(config, tmp_path / "solo", progress=False)
    train_seeds(config, [3], tmp_path / "batch", progress=False)
    solo, batch = tmp_path / "solo", RunDir.seed_folder(tmp_path / "batch", 3)
    assert rows(batch) == rows(solo) and len(rows(solo)) == 5
    for name in (RunDir.CHECKPOINT, RunDir.POLICY):
        ours, theirs = (torch.load(f / name, weights_only=True) for f in (batch, solo))
        pairs = list(zip(tensors(ours), tensors(theirs), strict=True))
        assert len(pairs) > 40 and all(torch.equal(a, b) for a, b in pairs)
    assert (batch / RunDir.CONFIG).read_text() == (solo / RunDir.CONFIG).read_text()


def test_each_seed_of_a_batch_is_its_solo_run(tmp_path):
    """Bit for bit on this project's machine (tests/test_ddpg_batch.py bounds the learners'
    difference where kernels round otherwise)."""
    config = tiny(600, schedule="linear")
    train_seeds(config, [0, 1], tmp_path / "batch", progress=False)
    for seed in (0, 1):
        train(tiny(600, schedule="linear", seed=seed), tmp_path / f"solo{seed}", progress=False)
        batch = RunDir.seed_folder(tmp_path / "batch", seed)
        assert rows(batch) == rows(tmp_path / f"solo{seed}")


def test_a_batch_resumes_exactly(tmp_path):
    # the help is gone at 300 steps: each seed's buffer is emptied and refilled
    options = {"schedule": "linear", "withdraw_steps": 300, "refill": 100}
    config = tiny(1200, **options)
    train_seeds(config, [0, 1], tmp_path / "whole", progress=False)
    half = tiny(600, **options)
    train_seeds(half, [0, 1], tmp_path / "halves", progress=False)
    train_seeds(config, [0, 1], tmp_path / "halves", resume=True, progress=False)
    for seed in (0, 1):
        whole, halves = (RunDir.seed_folder(tmp_path / f, seed) for f in ("whole", "halves"))
        assert rows(halves) == rows(whole) and len(rows(whole)) == 4


def test_a_batch_refuses_folders_that_hold_runs_before_writing(tmp_path):
    train_seeds(tiny(300), [1], tmp_path, progress=False)
    with pytest.raises(RunExistsError):
        train_seeds(tiny(300), [0, 1], tmp_path, progress=False)
    assert not RunDir.seed_folder(tmp_path, 0).exists()


def test_seed_lists():
    assert parse_seeds("8") == tuple(range(8))
    assert parse_seeds("0-7") == tuple(range(8))
    assert parse_seeds("0,2,5") == (0, 2, 5)
    assert parse_seeds("3-3,9") == (3, 9)
    for bad in ("3-1", "a", "", "0", "1,1", "-2", "1,"):
        with pytest.raises(SeedListError):
            parse_seeds(bad)


@pytest.mark.parametrize("seeds", ["3-1", "a", ""])
def test_train_refuses_a_bad_seed_list_in_one_line(seeds, tmp_path, capsys):
    code = guidewalk.main(["train", "--seeds", seeds, "--out", str(tmp_path), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "seeds" in err and len(err.strip().splitlines()) == 1


def test_train_command_writes_one_folder_per_seed(tmp_path, capsys):
    argv = ["train", "--seeds", "0,2", "--steps", "300", "--eval-every", "300", "--net", "16,16"]
    assert guidewalk.main([*argv, "--out", str(tmp_path), "--no-progress", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert [run["seed"] for run in result["runs"]] == [0, 2]
    for seed in (0, 2):
        folder = RunDir.seed_folder(tmp_path, seed)
        assert json.loads((folder / RunDir.CONFIG).read_text())["seed"] == seed
        assert (folder / RunDir.POLICY).exists() and len(rows(folder)) == 1
