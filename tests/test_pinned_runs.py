"""Short runs whose learning curves are pinned to numbers recorded from the trainer at af03f82:
a change to the trainer that changes what is learnt, by accident, fails here. A change that
means to must record them again and say why.

Each run has updates, evaluations, a checkpoint before its end and the final selection; the
compass's helped by the parent as its help is withdrawn, the infant's with mirrored
transitions. Numbers at 6 significant digits, as `.6g` gives them."""

import csv

import pytest

from rl.learning.config import TrainConfig
from rl.learning.run_dir import RunDir
from rl.learning.trainer import train

COLUMNS = (
    "step",
    "eval_return",
    "eval_distance",
    "eval_fell",
    "eval_success",
    "eval_band_failed",
    "assistance",
    "x",
    "train_return",
    "episodes",
)
SELECTION = {"select_top": 2, "select_starts": 3}
RUNS = {
    "compass": (
        TrainConfig(
            robot="compass",
            schedule="linear",
            steps=3000,
            eval_every=1000,
            checkpoint_every=2000,
            **SELECTION,
        ),
        [
            (1000, -10.0718, 0.810091, 5, 0, 3, 0.824958, "0.583333 0.583333", 8.18727, 1),
            (2000, -9.35935, -2.8867e-05, 5, 0, 3, 0.235702, "0.166667 0.166667", 4.08478, 2),
            (3000, -9.74551, 0.914029, 5, 0, 3, 0, "0 0", -8.69342, 8),
        ],
    ),
    "infant-planar": (
        TrainConfig(
            robot="infant-planar",
            steps=1000,
            eval_every=500,
            checkpoint_every=500,
            refill=0,  # the help is gone after the first iteration: updates go on
            **SELECTION,
        ),
        [
            (500, -12.3143, 0.201553, 5, 0, 8, 0, "0 0", -65.31, 1),
            (1000, -15.5519, 0.0494975, 5, 0, 4, 0, "0 0", -15.2577, 19),
        ],
    ),
}


@pytest.mark.parametrize("robot", list(RUNS))
def test_a_short_run_learns_what_it_learnt(tmp_path, robot):
    config, reference = RUNS[robot]
    train(config, tmp_path, progress=False)
    with (tmp_path / RunDir.PROGRESS).open(newline="") as handle:
        curve = [tuple(row[name] for name in COLUMNS) for row in csv.DictReader(handle)]
    assert len(curve) == len(reference)
    for row, expected in zip(curve, reference, strict=True):
        for name, value, pinned in zip(COLUMNS, row, expected, strict=True):
            if isinstance(pinned, str):
                assert value == pinned, name
            else:
                assert float(value) == pytest.approx(pinned, rel=1e-5, abs=1e-12), name
