"""`guidewalk view`: a run's rollout, or a robot's pose, in meshcat, as HTML, a video or a
filmstrip."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rl.faces.commands.policy_source import add_controller, add_policy_source, policy_source
from rl.faces.commands.values import finite, numbers, positive, size

__all__ = ["register", "run"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    view = subparsers.add_parser(
        "view",
        parents=[common],
        help="replay a rollout (or a robot's pose) in meshcat, as HTML or as a video",
        description="Replay the unassisted rollout of a training run's final policy, or a robot's "
        "standing pose (or a trajectory of its configurations), in the live meshcat viewer; "
        "--html and --video write files instead.",
    )
    add_policy_source(view, "a training run's folder")
    add_controller(view)
    view.add_argument("--robot", help="show this robot instead of a run (see `guidewalk robots`)")
    view.add_argument(
        "--trajectory",
        type=Path,
        help="with --robot: Pinocchio configurations q, one per row (.npy, .csv or text)",
    )
    view.add_argument("--dt", type=finite, default=0.01, help="trajectory sample spacing (s)")
    view.add_argument(
        "--assistance",
        type=numbers(float, 2, "BALANCE,PROPULSION"),
        metavar="BALANCE,PROPULSION",
        help="replay with the run's parent system at this strength (drawn as an arrow)",
    )
    view.add_argument("--seed", type=int, default=0, help="the start, as evaluate --seed")
    view.add_argument("--html", type=Path, help="write a standalone HTML animation")
    view.add_argument("--video", type=Path, help="write a GIF or MP4 (MuJoCo offscreen)")
    view.add_argument(
        "--filmstrip",
        type=Path,
        help="write a PNG of --frames frames side by side, 1/--fps s apart from --start",
    )
    view.add_argument(
        "--fps", type=positive, help="frames per second (default: 25 in a video, 10 in a filmstrip)"
    )
    view.add_argument("--frames", type=int, default=8, help="filmstrip frames")
    view.add_argument("--start", type=finite, default=3.0, help="filmstrip start (s)")
    view.add_argument(
        "--size",
        type=size,
        help="frame WIDTHxHEIGHT in pixels (default: 640x480 video, 240x320 filmstrip)",
    )
    view.add_argument(
        "--camera", choices=("side", "front"), default="side", help="camera of video and filmstrip"
    )
    view.add_argument("--no-wait", action="store_true", help="live viewer: do not wait for Ctrl-C")
    view.set_defaults(run=run)
    parsers["view"] = view


def run(args: argparse.Namespace) -> dict[str, Any]:
    replay, source = _replay(args)
    result: dict[str, Any] = {
        "source": source,
        "frames": len(replay.qpos),
        "duration": float(replay.times[-1]),
        "assisted": replay.forces is not None,
    }
    if args.html:
        from rl.faces.viewer import write_html

        result["html"] = str(write_html(replay, args.html))
    if args.video:
        from rl.faces.video import frame_count, write_video

        fps, (width, height) = args.fps or 25.0, args.size or (640, 480)
        result["video"] = str(write_video(replay, args.video, fps, width, height, args.camera))
        result["video_frames"] = frame_count(replay, fps)
    if args.filmstrip:
        from rl.faces.video import write_filmstrip

        interval, size = 1.0 / (args.fps or 10.0), args.size or (240, 320)
        strip = write_filmstrip(
            replay, args.filmstrip, args.start, interval, args.frames, *size, args.camera
        )
        result["filmstrip"] = str(strip)
    if not (args.html or args.video or args.filmstrip):
        from rl.faces.viewer import serve

        result["url"] = serve(replay, wait=not args.no_wait)
    return result


def _replay(args: argparse.Namespace):
    """The replay `view` shows and what it is of."""
    run_dir, best = policy_source(args)
    sources = (run_dir is not None) + (args.robot is not None) + (args.controller is not None)
    if sources != 1:
        raise ValueError(
            "view takes one of a run folder, --pretrained NAME, --controller ROBOT or --robot NAME"
        )
    if args.controller is not None:
        from rl.faces.replay import controller_replay

        replay = controller_replay(args.controller, args.seed)
        return replay, f"stepping controller on {args.controller}"
    if args.robot is None:
        from rl.faces.replay import run_replay

        source = args.pretrained or str(run_dir)
        return run_replay(run_dir, args.seed, args.assistance, best), source
    from rl.faces.replay import load_trajectory, pose_replay
    from robots.registry import get_robot

    robot = get_robot(args.robot)
    description = robot.description()
    if args.trajectory is None:
        return pose_replay(description, robot.standing_configuration(description), args.dt), (
            f"{args.robot} standing"
        )
    trajectory = load_trajectory(args.trajectory)
    return pose_replay(description, trajectory, args.dt), str(args.trajectory)
