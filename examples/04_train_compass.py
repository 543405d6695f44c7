"""Model p+or on the compass walker: DDPG with the parent system and the orthant reward.

Trains with the parent's help withdrawn on the curriculum, evaluates the final policy and the
best one (best_policy.pt) without help, and writes the run's figures (learning curve, assistance
schedule, orthant timeline and phase portrait of an unassisted rollout) into OUT/figures. The
default, 100k steps, takes 2-6 minutes on two cores (seed 0 first walks the virtual-gravity
baseline's 7.65 m at 50k steps). --quick trains 600 steps, only to show the pipeline.
"""

import argparse
from pathlib import Path

from rl.faces.figures import write_run_figures
from rl.learning.config import TrainConfig
from rl.learning.ddpg import DDPGConfig
from rl.learning.evaluation import evaluate_run
from rl.learning.run_dir import RunDir
from rl.learning.trainer import train

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out"))
parser.add_argument("--steps", type=int, default=100_000)
parser.add_argument("--seed", type=int, default=0)
parser.add_argument("--quick", action="store_true")
args = parser.parse_args()

budget = (
    {"steps": 600, "eval_every": 300, "ddpg": DDPGConfig(hidden=(32, 32))}
    if args.quick
    else {"steps": args.steps}
)
config = TrainConfig(
    robot="compass", reward="or", parent="tuned", schedule="curriculum", seed=args.seed, **budget
)
run = args.out / "p+or"
train(config, run, progress=not args.quick, overwrite=True)
for label, best in (("final", False), ("best", True)):
    if best and not RunDir(run).policy_path(best=True).exists():
        print("best: none (every unassisted evaluation fell)")
        continue
    evaluation = evaluate_run(run, episodes=3 if args.quick else 20, seed=args.seed, best=best)
    print(
        f"{label} policy, unassisted: {evaluation['distance_10s']:.2f} m in 10 s, "
        f"falls {evaluation['falls']}, cycle adherence {evaluation['cycle_adherence']:.2f}"
    )
for name, path in write_run_figures(run, args.out / "figures", seed=args.seed).items():
    print(f"{name}: {path}")
