"""Replays in meshcat: live in the browser, or as a standalone HTML animation.

The robot is drawn from its description's geoms (MuJoCo's types and sizes) placed at the
recorded body poses; the parent system's force, when it helped, is an arrow at the assisted body
whose length is proportional to the force (the robot's weight is `WEIGHT_LENGTH` long). The
camera looks at the sagittal plane from the robot's right and follows its pelvis along x.
meshcat keeps the scene in its zmq server, whose `get_scene` inlines three.js into the HTML, so
the file opens offline.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as tf
import numpy as np
from meshcat.animation import Animation

from rl.faces.replay import Replay
from robots.description import Geom

__all__ = ["CAMERA_OFFSET", "WEIGHT_LENGTH", "draw_replay", "geom_shapes", "serve", "write_html"]

WEIGHT_LENGTH = 0.5
"""Length (m) of the force arrow for a force equal to the robot's weight."""
CAMERA_OFFSET = (0.0, -3.0, 0.6)
"""Camera position relative to the point it looks at, in robot heights (world frame)."""
ARROW_COLOUR = 0x22AA22
LOOPS = 1000
"""Repetitions of the animation (three.js needs a number)."""


def _colour(rgba: tuple[float, float, float, float]) -> int:
    r, g, b = (round(255 * c) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _pose(pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
    """4x4 transform of a position and a (w, x, y, z) quaternion."""
    matrix = tf.quaternion_matrix(np.asarray(quat, dtype=float))
    matrix[:3, 3] = pos
    return matrix


def _aligning(axis: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """4x4 rotation taking the unit `axis` onto the direction of `direction`."""
    direction = direction / np.linalg.norm(direction)
    cross, dot = np.cross(axis, direction), float(np.dot(axis, direction))
    if np.linalg.norm(cross) < 1e-12:
        return np.eye(4) if dot > 0 else tf.rotation_matrix(np.pi, [1.0, 0.0, 0.0])
    return tf.rotation_matrix(np.arctan2(np.linalg.norm(cross), dot), cross)


_Y, _Z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
_Y_TO_Z = tf.rotation_matrix(np.pi / 2, [1.0, 0.0, 0.0])
"""three.js cylinders run along y, MuJoCo's along z: this rotation takes y to z."""


def geom_shapes(geom: Geom) -> list[tuple[mg.Geometry, np.ndarray]]:
    """meshcat shapes (with their transforms in the body frame) that draw one MuJoCo geom; a
    capsule is a cylinder and two spheres."""
    if geom.fromto is not None:
        start, end = np.array(geom.fromto[:3]), np.array(geom.fromto[3:])
        frame = _aligning(_Z, end - start) if np.any(end != start) else np.eye(4)
        frame[:3, 3] = (start + end) / 2
        half = np.linalg.norm(end - start) / 2
    else:
        frame = _pose(np.array(geom.pos), np.array(geom.quat))
        half = geom.size[1] if len(geom.size) > 1 else 0.0
    radius = geom.size[0]
    if geom.kind == "sphere":
        return [(mg.Sphere(radius), frame)]
    if geom.kind == "box":
        return [(mg.Box([2 * s for s in geom.size]), frame)]
    if geom.kind == "ellipsoid":
        return [(mg.Ellipsoid(list(geom.size)), frame)]
    shapes = [(mg.Cylinder(2 * half, radius), frame @ _Y_TO_Z)]
    if geom.kind == "capsule":
        for end in (-half, half):
            shapes.append((mg.Sphere(radius), frame @ tf.translation_matrix([0.0, 0.0, end])))
    return shapes


def _set_camera(vis: meshcat.Visualizer, height: float) -> None:
    """Look at the sagittal plane from the robot's right, at mid-height of a robot `height` tall."""
    offset = height * np.array(CAMERA_OFFSET)
    vis["/Cameras/default"].set_transform(tf.translation_matrix([0.0, 0.0, height / 2]))
    # the camera object's position is in three.js's y-up frame: (x, z, -y) of the world's
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [offset[0], offset[2], -offset[1]]
    )


def _draw_robot(vis: meshcat.Visualizer, replay: Replay) -> None:
    for body in replay.description.bodies:
        for index, geom in enumerate(body.geoms):
            material = mg.MeshLambertMaterial(color=_colour(geom.rgba), opacity=geom.rgba[3])
            for part, (shape, frame) in enumerate(geom_shapes(geom)):
                node = vis["robot"][body.name][f"{index}_{part}"]
                node.set_object(shape, material)
                node.set_transform(frame)
    if replay.forces is not None:
        material = mg.MeshLambertMaterial(color=ARROW_COLOUR)
        vis["force/shaft"].set_object(mg.Cylinder(0.8, 0.015), material)
        vis["force/shaft"].set_transform(tf.translation_matrix([0.0, 0.4, 0.0]))
        vis["force/head"].set_object(mg.Cylinder(0.2, radiusTop=0.0, radiusBottom=0.04), material)
        vis["force/head"].set_transform(tf.translation_matrix([0.0, 0.9, 0.0]))


def draw_replay(vis: meshcat.Visualizer, replay: Replay, robot: bool = True) -> None:
    """Draw the robot (and force arrow) and set the replay's animation; `robot=False` draws the
    empty stage only, seen by the replay's camera, to compare a rendering against.

    The camera follows the pelvis along x by moving the world (robot, arrow, grid and axes) back by
    the pelvis's x: meshcat's orbit controls keep looking at a fixed point."""
    _set_camera(vis, replay.height)
    if not robot:
        return
    _draw_robot(vis, replay)
    weight = replay.description.total_mass * np.linalg.norm(replay.description.gravity)
    shift = np.zeros((len(replay.qpos), 3))
    shift[:, 0] = -replay.body_positions(replay.pelvis)[:, 0]
    names = [body.name for body in replay.description.bodies]
    animation = Animation(default_framerate=round(1.0 / replay.dt))
    for k in range(len(replay.qpos)):
        with animation.at_frame(vis, k) as frame:
            for stage in ("/Grid", "/Axes"):
                frame[stage].set_transform(tf.translation_matrix(shift[k]))
            for b, name in enumerate(names):
                pose = _pose(replay.positions[k, b] + shift[k], replay.quaternions[k, b])
                frame["robot"][name].set_transform(pose)
            if replay.forces is not None:
                force = replay.forces[k]
                magnitude = float(np.linalg.norm(force))
                pose = _aligning(_Y, force) if magnitude > 0 else np.eye(4)
                pose[:3, 3] = replay.body_positions(replay.force_body)[k] + shift[k]
                frame["force"].set_transform(pose)
                length = max(WEIGHT_LENGTH * magnitude / weight, 1e-6)
                frame["force"].set_property("scale", "vector3", [1.0, length, 1.0])
    vis.set_animation(animation, play=True, repetitions=LOOPS)


@contextlib.contextmanager
def _visualizer() -> Iterator[meshcat.Visualizer]:
    """A meshcat visualizer on its own zmq server, stopped on exit."""
    with contextlib.redirect_stdout(sys.stderr):  # meshcat prints its URL: keep stdout JSON
        vis = meshcat.Visualizer()
    try:
        yield vis
    finally:
        server = vis.window.server_proc
        if server is not None:
            server.kill()
            server.wait()


def write_html(replay: Replay, path: str | Path, robot: bool = True) -> Path:
    """Write the replay as a standalone HTML animation (three.js inlined: it opens offline);
    `robot` as in `draw_replay`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with _visualizer() as vis:
        draw_replay(vis, replay, robot)
        path.write_text(vis.static_html())
    return path


def serve(replay: Replay, wait: bool = True) -> str:
    """Show the replay in the live meshcat viewer and return its URL; with `wait`, keep the
    server up until Ctrl-C."""
    with _visualizer() as vis:
        draw_replay(vis, replay)
        url = vis.url()
        if wait:
            print(f"meshcat viewer at {url} (Ctrl-C to stop)", flush=True)
            with contextlib.suppress(KeyboardInterrupt):
                while True:
                    time.sleep(1.0)
    return url
