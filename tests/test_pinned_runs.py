"""Short runs whose learning curves are pinned to numbers recorded from the trainer at af03f82:
a change to the trainer that changes what is learnt, by accident, fails here. A change that
means to must record them again and say why.

Float32 products round otherwise with and without AVX-512 (MKL and torch dispatch on it), and
a learning run carries the difference on. Each run has a curve per kind of machine and must
match one: "AVX-512" recorded at af03f82 on the machines the suite has passed on since, "AVX2"
at 559430c on an AMD EPYC Zen 3, which has no AVX-512 (its compass returns -8.92 at the first
evaluation, not -10.07).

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
        {
            "AVX-512": [
                (1000, -10.0718, 0.810091, 5, 0, 3, 0.824958, "0.583333 0.583333", 8.18727, 1),
                (2000, -9.35935, -2.8867e-05, 5, 0, 3, 0.235702, "0.166667 0.166667", 4.08478, 2),
                (3000, -9.74551, 0.914029, 5, 0, 3, 0, "0 0", -8.69342, 8),
            ],
            "AVX2": [
                (1000, -8.91977, -2.43816e-05, 5, 0, 3, 0.824958, "0.583333 0.583333", 17.7588, 1),
                (2000, -9.54519, 0.766391, 5, 0, 3, 0.235702, "0.166667 0.166667", 16.9197, 2),
                (3000, -7.95008, 1.46796, 5, 0, 2, 0, "0 0", -10.3499, 6),
            ],
        },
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
        {
            "AVX-512": [
                (500, -12.3143, 0.201553, 5, 0, 8, 0, "0 0", -65.31, 1),
                (1000, -15.5519, 0.0494975, 5, 0, 4, 0, "0 0", -15.2577, 19),
            ],
            "AVX2": [
                (500, -12.4225, 0.0648498, 5, 0, 7, 0, "0 0", -66.8749, 1),
                (1000, -14.5052, 0.0522704, 5, 0, 8, 0, "0 0", -12.7166, 31),
            ],
        },
    ),
}


def mismatch(curve: list[tuple[str, ...]], reference: list[tuple]) -> str | None:
    """The first figure where `curve` (progress.csv's strings) departs from `reference`, or
    None where it matches it throughout."""
    if len(curve) != len(reference):
        return f"{len(curve)} evaluations against {len(reference)}"
    for row, expected in zip(curve, reference, strict=True):
        for name, value, pinned in zip(COLUMNS, row, expected, strict=True):
            same = (
                value == pinned
                if isinstance(pinned, str)
                else float(value) == pytest.approx(pinned, rel=1e-5, abs=1e-12)
            )
            if not same:
                return f"{name} at step {row[0]}: {value}, pinned {pinned}"
    return None


@pytest.mark.parametrize("robot", list(RUNS))
def test_a_short_run_learns_what_it_learnt(tmp_path, robot):
    config, references = RUNS[robot]
    train(config, tmp_path, progress=False)
    with (tmp_path / RunDir.PROGRESS).open(newline="") as handle:
        curve = [tuple(row[name] for name in COLUMNS) for row in csv.DictReader(handle)]
    departures = {machine: mismatch(curve, reference) for machine, reference in references.items()}
    assert None in departures.values(), departures


def test_a_curve_that_departs_is_told_where():
    _, references = RUNS["infant-planar"]
    curve = [tuple(str(value) for value in row) for row in references["AVX2"]]
    assert mismatch(curve, references["AVX2"]) is None
    assert (
        mismatch(curve, references["AVX-512"])
        == "eval_return at step 500: -12.4225, pinned -12.3143"
    )
    assert mismatch(curve[:1], references["AVX2"]) == "1 evaluations against 2"
