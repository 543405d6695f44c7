"""Replays as videos: MuJoCo's offscreen rendering of the recorded qpos, written as GIF or MP4,
or as a filmstrip: one PNG of frames side by side, where a reader compares postures at a glance.

Rendering needs an OpenGL backend chosen before mujoco is imported: on a machine without a
display set MUJOCO_GL=egl (or osmesa); `guidewalk` does so itself. The camera follows the
pelvis and looks at the sagittal plane from the robot's right (as the meshcat viewer does), or
at the frontal plane from ahead of it (`VIEWS`).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np

from rl.faces.replay import Replay
from rl.faces.viewer import CAMERA_OFFSET

__all__ = ["FILL", "VIEWS", "frame_count", "render_frames", "write_filmstrip", "write_video"]

VIEWS = {"side": 90.0, "front": 180.0}
"""Camera azimuths (deg): "side" looks along +y, from the robot's right; "front" along -x, at
the robot walking towards the camera."""


FILL = 0.6
"""Share of the frame's height that the robot's standing height fills."""


def frame_count(replay: Replay, fps: float) -> int:
    """How many frames a video of the replay at `fps` holds (every `stride`-th sample)."""
    return len(range(0, len(replay.qpos), _stride(replay, fps)))


def _stride(replay: Replay, fps: float) -> int:
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    return max(1, round(1.0 / (fps * replay.dt)))


def render_frames(
    replay: Replay,
    fps: float = 25.0,
    width: int = 640,
    height: int = 480,
    view: str = "side",
    start: float = 0.0,
    count: int | None = None,
) -> Iterator[np.ndarray]:
    """RGB frames (height, width, 3) of the replay, one every 1/fps seconds of it from `start`
    (s), at most `count` of them, seen from `view` (`VIEWS`)."""
    if view not in VIEWS:
        raise ValueError(f"view must be one of {', '.join(VIEWS)}, got {view!r}")
    model = replay.model
    data = mujoco.MjData(model)
    pelvis = replay.body_positions(replay.pelvis)
    size = replay.height
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    fovy = np.radians(model.vis.global_.fovy)
    camera.distance = size / (FILL * 2.0 * np.tan(fovy / 2.0))
    camera.azimuth = VIEWS[view]
    camera.elevation = -float(np.degrees(np.arctan2(CAMERA_OFFSET[2], -CAMERA_OFFSET[1])))
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    with mujoco.Renderer(model, height, width) as renderer:
        first = min(len(replay.qpos) - 1, max(0, round(start / replay.dt)))
        samples = range(first, len(replay.qpos), _stride(replay, fps))
        for k in samples if count is None else samples[:count]:
            data.qpos[:] = replay.qpos[k]
            mujoco.mj_forward(model, data)
            # both views follow the pelvis sideways too, so that a 3D walker that drifts
            # stays the same size in the side view
            camera.lookat[:] = (pelvis[k, 0], pelvis[k, 1], size / 2)
            renderer.update_scene(data, camera)
            yield renderer.render().copy()


def write_video(
    replay: Replay,
    path: str | Path,
    fps: float = 25.0,
    width: int = 640,
    height: int = 480,
    view: str = "side",
) -> Path:
    """Write the replay as a GIF (looping) or MP4 (H.264 via imageio-ffmpeg), by suffix."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"video files are .gif or .mp4, got {path.name!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    frames = render_frames(replay, fps, width, height, view)
    if suffix == ".gif":
        imageio.mimwrite(path, list(frames), format="GIF", duration=1000.0 / fps, loop=0)
    else:
        with imageio.get_writer(path, format="FFMPEG", fps=fps, macro_block_size=1) as writer:
            for frame in frames:
                writer.append_data(frame)
    return path


def write_filmstrip(
    replay: Replay,
    path: str | Path,
    start: float = 3.0,
    interval: float = 0.1,
    count: int = 8,
    width: int = 240,
    height: int = 320,
    view: str = "side",
) -> Path:
    """Write `count` frames, `interval` s apart from `start` s, side by side as one PNG (the
    whole strip, `count` * `width` pixels wide): a stride, step by step."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"a filmstrip is a .png, got {path.name!r}")
    if count < 1 or not interval > 0.0:
        raise ValueError(f"a filmstrip needs count >= 1 and interval > 0, got {count}, {interval}")
    frames = list(render_frames(replay, 1.0 / interval, width, height, view, start, count))
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(path, np.concatenate(frames, axis=1))
    return path
