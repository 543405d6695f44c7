"""Seeing the gait: replays, the meshcat HTML (offline, and drawn: checked in headless Chromium),
the video and a run's figures."""

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import pytest

import guidewalk
from rl.faces.replay import pose_replay
from rl.faces.viewer import geom_shapes, write_html
from rl.learning.ddpg import DDPGConfig
from rl.learning.trainer import TrainConfig, train
from robots.description import Geom
from robots.registry import get_robot

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
WIDTH, HEIGHT = 800, 600


def view(capsys, *argv):
    assert guidewalk.main(["view", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    config = TrainConfig(
        steps=300,
        eval_every=300,
        checkpoint_every=300,
        ddpg=DDPGConfig(hidden=(16, 16), learning_starts=100, batch_size=32),
    )
    train(config, out, progress=False)
    return out


@pytest.fixture(scope="module")
def standing():
    robot = get_robot("compass")
    return pose_replay(robot.description(), robot.standing_configuration(), 0.01)


def test_capsule_is_a_cylinder_between_two_spheres():
    shapes = geom_shapes(Geom("capsule", (0.02,), fromto=(0.0, 0.0, 0.0, 0.0, 0.0, -1.0)))
    assert [type(shape).__name__ for shape, _ in shapes] == ["Cylinder", "Sphere", "Sphere"]
    centres = sorted(frame[2, 3] for _, frame in shapes)
    assert centres == pytest.approx([-1.0, -0.5, 0.0])
    # the cylinder's axis (three.js: y) is along the capsule
    assert shapes[0][1][:3, 1] == pytest.approx([0.0, 0.0, -1.0])


def test_standing_pose_stands_on_the_floor(standing):
    assert standing.qpos.shape == (1, 4)
    feet = [standing.body_positions(leg)[0] for leg in ("leg_a", "leg_b")]
    hip = standing.body_positions("hip")[0]
    assert hip[2] == pytest.approx(1.0)  # the foot sites (sphere centres) are on the floor
    assert all(foot == pytest.approx(hip) for foot in feet)  # legs hang from the hip


def test_html_needs_nothing_online(tmp_path, standing):
    html = write_html(standing, tmp_path / "standing.html").read_text()
    assert "MeshCat.Viewer" in html and "set_animation" in html
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", html))
    assert urls <= {"http://www.w3.org/1999/xhtml"}  # a namespace name, never fetched
    assert not re.search(r"<(script|link|img)[^>]+(src|href)=", html)


def _screenshot(html, png):
    profile = tempfile.mkdtemp()
    subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--use-gl=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={profile}",
            "--virtual-time-budget=3000",
            f"--screenshot={png}",
            f"--window-size={WIDTH},{HEIGHT}",
            html.as_uri(),
        ],
        check=True,
        capture_output=True,
        timeout=120,
    )
    shutil.rmtree(profile, ignore_errors=True)
    import imageio.v3 as iio

    return iio.imread(png)[:, :, :3].astype(int)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (CI installs it)")
def test_chromium_draws_the_robot_where_it_stands(tmp_path, standing):
    robot = _screenshot(write_html(standing, tmp_path / "robot.html"), tmp_path / "robot.png")
    stage = write_html(standing, tmp_path / "empty.html", robot=False)
    empty = _screenshot(stage, tmp_path / "empty.png")
    assert robot.shape == (HEIGHT, WIDTH, 3)
    assert empty.std() > 5  # the stage itself rendered (sky gradient, grid): WebGL works
    changed = np.abs(robot - empty).max(axis=2) > 40
    rows, columns = np.nonzero(changed)
    # the 1-m walker stands at the centre, seen from 3 m: a tall thin figure there, nothing else
    assert changed.sum() > 300
    assert abs(columns.mean() - WIDTH / 2) < 20
    assert rows.max() - rows.min() > 100 and columns.max() - columns.min() < 40
    assert rows.max() > HEIGHT / 2 - 10  # down to the floor, which is mid-screen


def test_view_run_with_assistance_draws_the_force(capsys, tmp_path, run_dir):
    result = view(capsys, str(run_dir), "--assistance", "1,1", "--html", str(tmp_path / "r.html"))
    assert result["assisted"] is True and result["frames"] > 1
    html = (tmp_path / "r.html").read_text()
    assert "force" in html and "scale" in html


def test_figures_of_a_run(capsys, tmp_path, run_dir):
    assert guidewalk.main(["figures", str(run_dir), "--out", str(tmp_path), "--json"]) == 0
    written = json.loads(capsys.readouterr().out)
    assert set(written) == {
        "learning_curve",
        "assistance_schedule",
        "orthant_timeline",
        "phase_portrait",
    }
    assert all(os.path.getsize(path) > 10_000 for path in written.values())


def _gl_works() -> bool:
    probe = (
        "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); "
        "mujoco.Renderer(m, 8, 8).render()"
    )
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return (
        subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True).returncode == 0
    )


@pytest.mark.skipif(not _gl_works(), reason="no offscreen OpenGL backend (EGL) for MuJoCo")
def test_video_of_a_trajectory(tmp_path):
    import imageio.v3 as iio

    q = get_robot("compass").standing_configuration()
    swing = np.linspace(0.0, 0.4, 6)
    trajectory = np.array([[q[0], q[1], a, -a] for a in swing])
    np.save(tmp_path / "q.npy", trajectory)
    gif = tmp_path / "swing.gif"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "guidewalk",
            "view",
            "--robot",
            "compass",
            "--trajectory",
            str(tmp_path / "q.npy"),
            "--dt",
            "0.04",
            "--fps",
            "25",
            "--size",
            "160x120",
            "--video",
            str(gif),
        ],
        check=True,
        capture_output=True,
        cwd=tmp_path,
    )
    frames = iio.imread(gif, index=None)
    assert frames.shape == (6, 120, 160, 3)
    assert np.abs(frames[-1].astype(int) - frames[0]).max() > 50  # the legs moved


@pytest.mark.skipif(not _gl_works(), reason="no offscreen OpenGL backend (EGL) for MuJoCo")
def test_filmstrip_of_a_trajectory_side_and_front(tmp_path):
    import imageio.v3 as iio

    q = get_robot("compass").standing_configuration()
    trajectory = np.array([[q[0], q[1], a, -a] for a in np.linspace(0.0, 0.4, 10)])
    np.save(tmp_path / "q.npy", trajectory)
    strips = {}
    for camera in ("side", "front"):
        strips[camera] = tmp_path / f"{camera}.png"
        argv = ["view", "--robot", "compass", "--trajectory", str(tmp_path / "q.npy")]
        argv += ["--dt", "0.04", "--fps", "12.5", "--start", "0.08", "--frames", "3"]
        argv += ["--size", "100x120", "--camera", camera, "--filmstrip", str(strips[camera])]
        subprocess.run([sys.executable, "-m", "guidewalk", *argv], check=True, cwd=tmp_path)
    side, front = iio.imread(strips["side"]), iio.imread(strips["front"])
    assert side.shape == front.shape == (120, 300, 3)  # samples 2, 4 and 6, side by side
    first, last = side[:, :100].astype(int), side[:, 200:].astype(int)
    assert np.abs(last - first).max() > 50  # the legs opened
    assert np.abs(front.astype(int) - side).max() > 50  # another camera


def test_a_replay_is_framed_by_the_top_of_the_robot_not_its_highest_joint():
    entry = get_robot("infant-planar")
    description = entry.description()
    replay = pose_replay(description, entry.standing_configuration(description)[None], 0.01)
    # The welded torso and head stand on the pelvis: the top of the head, 0.778 m, against the
    # highest body origin's 0.405 m (a camera framing those cut the head off).
    assert replay.height == pytest.approx(0.778, abs=0.005)
    assert replay.positions[0, :, 2].max() == pytest.approx(0.405, abs=0.005)
