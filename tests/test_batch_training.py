"""Seeds trained together (`run_batch`, `train --seeds`): a batch of one is the solo run, bit for
bit; each seed of a batch is its solo run; a batch resumes exactly; seed lists."""

import contextlib
import csv
import io
import json

import numpy as np
import pytest
import torch

import guidewalk
from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPGConfig
from rl.learning.evaluation import evaluate_run, evaluate_seeds
from rl.learning.run_dir import RunDir, RunExistsError
from rl.learning.trainer import SeedListError, parse_seeds, train, train_seeds
from toolbox.errors import GuidewalkError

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
    ours, theirs = (sorted((f / RunDir.REPLAY).iterdir()) for f in (batch, solo))
    assert ours and [p.name for p in ours] == [p.name for p in theirs]
    assert all(a.read_bytes() == b.read_bytes() for a, b in zip(ours, theirs, strict=True))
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


def test_seeds_split_over_processes_train_as_one_batch(tmp_path, capsys):
    config = tiny(600, schedule="linear")
    one = train_seeds(config, [0, 1, 2], tmp_path / "one", progress=False)
    split = train_seeds(config, [0, 1, 2], tmp_path / "two", progress=False, workers=2)
    assert list(split) == [0, 1, 2] and split.keys() == one.keys()
    for seed in (0, 1, 2):
        ours, theirs = (RunDir.seed_folder(tmp_path / name, seed) for name in ("two", "one"))
        assert rows(ours) == rows(theirs)
    with pytest.raises(RunExistsError):  # refused in the parent, before any process starts
        train_seeds(config, [0, 1], tmp_path / "two", progress=False, workers=2)
    argv = ["train", "--steps", "300", "--workers", "2", "--out", str(tmp_path / "solo")]
    assert guidewalk.main(argv) == 2
    assert "give --seeds" in capsys.readouterr().err
    with pytest.raises(ValueError, match="workers"):
        train_seeds(config, [0, 1], tmp_path / "none", workers=0)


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
    with pytest.raises(SeedListError, match="seed 0 alone is 1 or 0-0"):
        parse_seeds("0")


@pytest.mark.parametrize("seeds", ["3-1", "a", ""])
def test_train_refuses_a_bad_seed_list_in_one_line(seeds, tmp_path, capsys):
    code = guidewalk.main(["train", "--seeds", seeds, "--out", str(tmp_path), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "seeds" in err and len(err.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def trained_seeds(tmp_path_factory):
    """`train --seeds 0,2` on tiny budgets: the folder and the command's JSON."""
    out = tmp_path_factory.mktemp("seeds")
    argv = ["train", "--seeds", "0,2", "--steps", "300", "--eval-every", "300", "--net", "16,16"]
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        assert guidewalk.main([*argv, "--out", str(out), "--no-progress", "--json"]) == 0
    return out, json.loads(stdout.getvalue())


def test_train_command_writes_one_folder_per_seed(trained_seeds):
    out, result = trained_seeds
    assert [run["seed"] for run in result["runs"]] == [0, 2]
    for seed in (0, 2):
        folder = RunDir.seed_folder(out, seed)
        assert json.loads((folder / RunDir.CONFIG).read_text())["seed"] == seed
        assert (folder / RunDir.POLICY).exists() and len(rows(folder)) == 1


def test_evaluate_describes_every_seed_of_a_folder(trained_seeds, capsys):
    out, _ = trained_seeds
    assert guidewalk.main(["evaluate", str(out), "--episodes", "2", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert list(result["seeds"]) == ["0", "2"]
    solo = [evaluate_run(RunDir.seed_folder(out, s), episodes=2) for s in (0, 2)]
    for seed, run in zip(("0", "2"), solo, strict=True):
        assert result["seeds"][seed]["distance"] == run["distance"]
        episodes = result["seeds"][seed]["per_episode"]
        assert [e["distance"] for e in episodes] == [e["distance"] for e in run["per_episode"]]
    distance = result["across_seeds"]["distance"]
    assert distance["median"] == pytest.approx(np.median([run["distance"] for run in solo]))
    assert distance["n"] == 2 and distance["q25"] <= distance["median"] <= distance["q75"]
    assert result["in_band"] == sum(run["in_band"] for run in solo)
    failing = [name for run in solo for name in run["failed"]]
    assert result["failed"] == {name: failing.count(name) for name in set(failing)}
    assert guidewalk.main(["evaluate", str(out), "--episodes", "2"]) == 0
    text = capsys.readouterr().out
    assert "2 seeds" in text and f"in the gait band: {result['in_band']} of 2 seeds" in text


def test_evaluate_best_judges_a_seed_without_a_best_policy_by_its_final_one(trained_seeds, capsys):
    out, _ = trained_seeds
    RunDir.seed_folder(out, 2).joinpath(RunDir.BEST_POLICY).unlink(missing_ok=True)
    assert guidewalk.main(["evaluate", str(out), "--best", "--episodes", "1", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["policy"] == RunDir.BEST_POLICY and list(result["seeds"]) == ["0", "2"]
    assert result["seeds"]["2"]["policy"] == RunDir.POLICY  # kept, not left out
    assert guidewalk.main(["evaluate", str(RunDir.seed_folder(out, 2)), "--best"]) == 2
    assert "kept a best policy" in capsys.readouterr().err


def test_evaluate_seeds_takes_the_seeds_asked_for_and_refuses_a_missing_one(trained_seeds):
    out, _ = trained_seeds
    assert list(evaluate_seeds(out, episodes=1, seeds=[2])["seeds"]) == ["2"]
    with pytest.raises(GuidewalkError, match="no run of seed 1, 3"):
        evaluate_seeds(out, episodes=1, seeds=[0, 1, 3])


def test_evaluate_refuses_a_folder_without_runs_in_one_line(tmp_path, capsys):
    (tmp_path / "seed0").mkdir()  # no run in it
    assert guidewalk.main(["evaluate", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "holds neither a run nor" in err and len(err.strip().splitlines()) == 1
