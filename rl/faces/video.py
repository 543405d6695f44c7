"""Replays as videos: MuJoCo's offscreen rendering of the recorded qpos, written as GIF or MP4.

Rendering needs an OpenGL backend chosen before mujoco is imported: on a machine without a
display set MUJOCO_GL=egl (or osmesa); `guidewalk` does so itself. The camera looks at the
sagittal plane from the robot's right and follows its pelvis, as the meshcat viewer does.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np

from rl.faces.replay import Replay
from rl.faces.viewer import CAMERA_OFFSET

__all__ = ["frame_count", "render_frames", "write_video"]


def frame_count(replay: Replay, fps: float) -> int:
    """How many frames a video of the replay at `fps` holds (every `stride`-th sample)."""
    return len(range(0, len(replay.qpos), _stride(replay, fps)))


def _stride(replay: Replay, fps: float) -> int:
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    return max(1, round(1.0 / (fps * replay.dt)))


def render_frames(
    replay: Replay, fps: float = 25.0, width: int = 640, height: int = 480
) -> Iterator[np.ndarray]:
    """RGB frames (height, width, 3) of the replay, one every 1/fps seconds of it."""
    model = replay.model
    data = mujoco.MjData(model)
    pelvis = replay.body_positions(replay.pelvis)
    size = replay.height
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance = size * float(np.linalg.norm(CAMERA_OFFSET))
    camera.azimuth = 90.0  # looking along +y, from the robot's right
    camera.elevation = -float(np.degrees(np.arctan2(CAMERA_OFFSET[2], -CAMERA_OFFSET[1])))
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    with mujoco.Renderer(model, height, width) as renderer:
        for k in range(0, len(replay.qpos), _stride(replay, fps)):
            data.qpos[:] = replay.qpos[k]
            mujoco.mj_forward(model, data)
            camera.lookat[:] = (pelvis[k, 0], 0.0, size / 2)
            renderer.update_scene(data, camera)
            yield renderer.render().copy()


def write_video(
    replay: Replay, path: str | Path, fps: float = 25.0, width: int = 640, height: int = 480
) -> Path:
    """Write the replay as a GIF (looping) or MP4 (H.264 via imageio-ffmpeg), by suffix."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"video files are .gif or .mp4, got {path.name!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    frames = render_frames(replay, fps, width, height)
    if suffix == ".gif":
        imageio.mimwrite(path, list(frames), format="GIF", duration=1000.0 / fps, loop=0)
    else:
        with imageio.get_writer(path, format="FFMPEG", fps=fps, macro_block_size=1) as writer:
            for frame in frames:
                writer.append_data(frame)
    return path
