"""The paper's experiment in a short setting: p+or, or, p+for and for over seeds.

Trains the guide model (parent system + orthant reward) and its three controls, each over a few
seeds on a local process pool, and writes the table (OUT/experiment/table.md: mean and 95 %
confidence interval over seeds) and the learning curves with confidence bands
(OUT/experiment/learning_curves.png). The default (2 seeds x 5k steps) is far too short to
separate the models, only to run the pipeline in minutes; the paper's setting is
`guidewalk experiment --seeds 5 --steps 100000`. --quick: 1 seed x 300 steps.
"""

import argparse
from pathlib import Path

from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPGConfig
from rl.learning.experiment import run_experiment

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out"))
parser.add_argument("--seeds", type=int, default=2)
parser.add_argument("--steps", type=int, default=5_000)
parser.add_argument("--workers", type=int, default=2)
parser.add_argument("--quick", action="store_true")
args = parser.parse_args()

seeds, steps = (1, 300) if args.quick else (args.seeds, args.steps)
base = TrainConfig(
    robot="compass",
    steps=steps,
    eval_every=min(1_000, steps),
    ddpg=DDPGConfig(hidden=(32, 32)),
)
summary = run_experiment(
    base, seeds, args.out / "experiment", workers=args.workers, progress=print, overwrite=True
)
print((args.out / "experiment" / "table.md").read_text())
print("figure:", summary["figure"])
