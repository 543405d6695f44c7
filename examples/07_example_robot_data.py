"""Robots from example-robot-data: ODRI's Bolt and PAL's Talos legs, described once for both
Pinocchio and MuJoCo.

For each robot prints its mass, leg length, degrees of freedom, the torques it needs to stand and
how closely its Pinocchio and MuJoCo models agree, and writes its standing pose as a meshcat HTML
file (OUT/<robot>_standing.html). --quick checks the dynamics at 2 random states instead of 10.
"""

import argparse
from pathlib import Path

from rl.faces.replay import pose_replay
from rl.faces.viewer import write_html
from robots.analysis import analyze_robot
from robots.registry import get_robot

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out"))
parser.add_argument("--robots", default="bolt,talos_legs")
parser.add_argument("--quick", action="store_true")
args = parser.parse_args()

for name in args.robots.split(","):
    summary = analyze_robot(name, states=2 if args.quick else 10)
    print(
        f"{name}: {summary['total_mass']:.2f} kg, leg {summary['leg_length']:.3f} m, "
        f"{summary['dof']} dof, standing CoM at {summary['standing_com_height']:.3f} m"
    )
    print("  Pinocchio vs MuJoCo:", summary["mujoco_check"])
    robot = get_robot(name)
    description = robot.description()
    replay = pose_replay(description, robot.standing_configuration(description), 0.01)
    print("  standing pose:", write_html(replay, args.out / f"{name}_standing.html"))
