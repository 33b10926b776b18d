"""``fsjf view RESULT.npz``: play a result in meshcat, live or as a self-contained HTML file.

Live (the default): starts meshcat's server on 127.0.0.1, prints its URL, waits for a
browser (unless ``--no-wait``), plays the motion in real time (times ``--speed``), then
keeps serving until Ctrl-C (or returns, with ``--exit-after-play``).  The server process
is stopped on every way out: normal return, Ctrl-C, SIGTERM, or an error.

``--html FILE``: writes the offline replay page instead (no server).

The robot is the result's (:func:`fsjf.viz.robot_for_result`): its URDF file, or, when that
file is gone, the URDF text the result stores.  A URDF file that changed since the run is
refused unless ``--force``.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
import time

from fsjf.errors import InvalidArgumentError
from fsjf.fileio import check_output_dir


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf view`` parser: description, options and ``func`` (built on first use)."""
    parser.description = (
        "Show a result .npz (from a simulation): the arm with its passive joints in red/orange, "
        "the ee frame and path, the desired path, and the centre of mass.  Live by default "
        "(meshcat server on 127.0.0.1; Ctrl-C quits), or a self-contained offline HTML page."
    )
    parser.add_argument("result", metavar="RESULT.npz", help="result file (fsjf.sim.simulate.save_result)")
    parser.add_argument(
        "--html", default=None, metavar="FILE", help="write an offline replay page, no server"
    )
    parser.add_argument(
        "--speed", default="1", metavar="X", help="playback speed (sim s per wall s, default 1)"
    )
    parser.add_argument("--fps", default="30", metavar="N", help="frames per second (default 30)")
    parser.add_argument(
        "--robot", default=None, metavar="PATH", help="URDF (or robot name) to use instead of the result's"
    )
    parser.add_argument(
        "--ee-frame", default=None, metavar="FRAME", help="end-effector frame (default: the result's)"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="use the result's URDF file even if it changed since the run (its SHA-256 differs)",
    )
    live = parser.add_argument_group("live viewer")
    live.add_argument("--loop", action="store_true", help="replay until Ctrl-C")
    live.add_argument("--no-wait", action="store_true", help="play at once, without waiting for a browser")
    live.add_argument("--exit-after-play", action="store_true", help="stop the server once playback ends")
    parser.set_defaults(func=run)


def _positive(option: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError as exc:
        raise InvalidArgumentError(option, text, "a number > 0") from exc
    if not (math.isfinite(value) and value > 0):
        raise InvalidArgumentError(option, text, "a finite number > 0")
    return value


def run(args: argparse.Namespace) -> int:
    from fsjf import viz

    speed = _positive("--speed", args.speed)
    fps = _positive("--fps", args.fps)
    if fps > 240:
        raise InvalidArgumentError("--fps", args.fps, "at most 240")
    if args.html is not None:
        check_output_dir(args.html)
    replay = viz.load_replay(args.result)
    robot = viz.robot_for_result(replay, urdf=args.robot, ee_frame=args.ee_frame, force=args.force)
    for note in robot.notes:
        if note.startswith(viz.REBUILT_NOTE):
            print(f"fsjf view: note: {note}", file=sys.stderr)
    if args.html is not None:
        path = viz.write_replay_html(robot, replay, args.html, fps=fps, speed=speed)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        return 0
    return _live(viz, robot, replay, args, speed, fps)


def _live(viz, robot, replay, args, speed: float, fps: float) -> int:
    scene = viz.ArmScene(robot, replay.joints("passive"), replay.joints("locked"))
    restore = None
    if threading.current_thread() is threading.main_thread():
        restore = signal.signal(signal.SIGTERM, _terminate)
    try:
        with viz.LiveViewer() as viewer:
            print(f"fsjf view: meshcat at {viewer.url} (server pid {viewer.pid})", flush=True)
            with viewer.answering() as vis:
                scene.draw(vis, replay)
                scene.show(vis, replay.q[0])
            if scene.skipped:
                print(
                    f"fsjf view: note: not drawn (unsupported or unreadable geometry): {scene.skipped}",
                    file=sys.stderr,
                )
            if replay.status < 0:
                print(f"fsjf view: note: the simulation stopped early: {replay.message}", file=sys.stderr)
            if not args.no_wait:
                print("fsjf view: waiting for a browser on that URL (Ctrl-C quits)", flush=True)
                viewer.wait_for_browser()
            frames = viz.play(viewer, scene, replay, speed=speed, fps=fps, loop=args.loop)
            print(f"fsjf view: played {replay.t[-1] - replay.t[0]:g} s in {frames} frames", flush=True)
            if not args.exit_after_play:
                print("fsjf view: Ctrl-C quits", flush=True)
                while True:
                    time.sleep(0.5)
    finally:
        if restore is not None:
            signal.signal(signal.SIGTERM, restore)
    return 0


def _terminate(signum, frame):
    print("fsjf view: terminated", file=sys.stderr)
    raise SystemExit(128 + signum)
