"""Seeing a gait: a walking compass replayed in meshcat (a standalone HTML file), as a video, and
as the orthant timeline and phase portrait of the same rollout.

The gait is Asano's virtual-gravity walker (the model-based baseline) in the MuJoCo environment
`guidewalk/Compass-v0`, so that there is a gait to see without training. Writes OUT/gait.html
(opens offline in any browser), OUT/gait_orthants.png, OUT/gait_phase_portrait.png and, when
MuJoCo can render offscreen (EGL or OSMesa), OUT/gait.gif and a filmstrip OUT/gait_frames.png.
--quick replays 2 s instead of 10 s.
"""

import argparse
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render without a display

import gymnasium as gym
import imageio.v3 as iio
import numpy as np

from controllers.virtual_gravity import VirtualGravityController
from rl.faces.replay import record_rollout
from rl.faces.video import render_frames, write_video
from rl.faces.viewer import write_html
from rl.learning.baselines import ENV_ID, normalised_action
from robots.compass import compass_description
from toolbox.compass import CompassWalker
from toolbox.plots import plot_orthant_timeline, plot_phase_portrait

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", type=Path, default=Path("out"))
parser.add_argument("--seconds", type=float, default=10.0)
parser.add_argument("--quick", action="store_true")
args = parser.parse_args()
args.out.mkdir(parents=True, exist_ok=True)

walker = CompassWalker("harnack")
controller = VirtualGravityController(walker, virtual_slope=0.07)
env = gym.make(
    ENV_ID,
    params=walker.params,
    torque_range=controller.u_range,
    episode_duration=2.0 if args.quick else args.seconds,
)
replay = record_rollout(
    env,
    lambda obs: normalised_action(
        controller.actuator_torques(obs.astype(float)), controller.u_range
    ),
    compass_description(walker.params),
)
env.close()
hip = replay.body_positions("hip")
print(f"{replay.times[-1]:.1f} s replayed, the hip walked {hip[-1, 0] - hip[0, 0]:.2f} m")
print("meshcat animation:", write_html(replay, args.out / "gait.html"))

title = f"Virtual-gravity compass gait in MuJoCo ({replay.times[-1]:.0f} s)"
for name, fig in (
    ("gait_orthants.png", plot_orthant_timeline(replay.times, replay.states, title=title)),
    ("gait_phase_portrait.png", plot_phase_portrait(replay.states, title=title)),
):
    fig.savefig(args.out / name, dpi=110)
    print("figure:", args.out / name)

try:
    print("video:", write_video(replay, args.out / "gait.gif", fps=12.5, width=320, height=240))
    frames = list(render_frames(replay, fps=2.5, width=240, height=240))[:6]
    iio.imwrite(args.out / "gait_frames.png", np.concatenate(frames, axis=1))
    print("filmstrip:", args.out / "gait_frames.png")
except Exception as exc:  # no OpenGL backend: the HTML and the figures are still written
    print(f"no offscreen rendering here ({type(exc).__name__}: {exc}); skipped the video")
