"""The self-contained, offline replay page: meshcat's viewer script inline, the scene and
a meshcat ``Animation`` as embedded messages, so that it plays from ``file://`` with no
network.

``replay.html#t=12.5`` opens paused at t = 12.5 s of playback; ``#legend=0`` hides the
legend.  No meshcat server is involved: the commands are recorded in process
(:class:`_Recorder`).
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

import numpy as np

from fsjf.errors import InvalidArgumentError
from fsjf.fileio import atomic_write_text, check_output_dir
from fsjf.robot.model import Robot
from fsjf.viz.replay_data import ReplayData, as_replay, check_fits, resample
from fsjf.viz.scene import (
    COM_RGB,
    DESIRED_PATH_RGB,
    EE_PATH_RGB,
    LOCKED_JOINT_RGBA,
    PASSIVE_JOINT_RGBA,
    PASSIVE_LINK_RGBA,
    ArmScene,
)


class _Recorder:
    """A meshcat "window" that keeps the scene's commands instead of sending them to a server.

    ``meshcat.Visualizer(window=_Recorder())`` then works as usual; ``static_html()`` asks
    :meth:`get_scene` for the page.  Floats are packed in single precision (~1 um at 10 m).
    """

    def __init__(self, title: str = "fsjf replay", legend: str = ""):
        self.commands: dict[tuple, bytes] = {}
        self.title, self.legend = title, legend

    def send(self, command) -> None:
        import umsgpack

        data = command.lower()
        kind, path = data["type"], data["path"]
        if kind == "delete":
            prefix = path.rstrip("/") + "/"
            for key in [k for k in self.commands if k[1] == path or k[1].startswith(prefix)]:
                del self.commands[key]
            return
        key = (kind, path, data.get("property"))
        self.commands.pop(key, None)  # a repeated command moves to the end
        self.commands[key] = umsgpack.packb(data, force_float_precision="single")

    def get_scene(self) -> str:
        import meshcat

        script = Path(meshcat.__file__).with_name("viewer").joinpath("dist", "main.min.js").read_text("utf-8")
        ordered = sorted(self.commands.items(), key=lambda item: item[0][0] == "set_animation")
        blobs = ",\n".join(f'"{base64.b64encode(data).decode("ascii")}"' for _, data in ordered)
        return _PAGE.format(
            title=html.escape(self.title), legend=self.legend, viewer_js=script, commands=blobs
        )


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; overflow: hidden; font: 13px/1.35 sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#fsjf-legend {{ position: absolute; left: 8px; top: 8px; padding: 6px 9px; color: #222;
  background: rgba(255, 255, 255, 0.82); border-radius: 4px; pointer-events: none; }}
#fsjf-legend i {{ display: inline-block; width: 10px; height: 10px; margin-right: 5px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="fsjf-legend">{legend}</div>
<script>
{viewer_js}
</script>
<script>
(function () {{
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  var commands = [
{commands}
  ];
  commands.forEach(function (text) {{
    var raw = atob(text), bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
  }});
  var params = new URLSearchParams(window.location.hash.slice(1));
  if (params.has("t")) {{
    viewer.animator.pause();
    viewer.animator.seek(parseFloat(params.get("t")));
  }}
  if (params.get("legend") === "0") document.getElementById("fsjf-legend").style.display = "none";
}})();
</script>
</body>
</html>
"""


def _legend(robot: Robot, replay: ReplayData) -> str:
    def swatch(rgb, text):
        r, g, b = (int(round(255 * c)) for c in rgb[:3])
        return f'<i style="background: rgb({r}, {g}, {b})"></i>{html.escape(text)}'

    meta = replay.metadata
    name = meta.get("scenario") or Path(replay.source).stem
    passive = ", ".join(map(str, replay.joints("passive"))) or "none"
    rows = [
        f"<b>{html.escape(str(name))}</b> &mdash; {html.escape(Path(robot.source).stem)}, "
        f"t = {replay.t[0]:g}..{replay.t[-1]:g} s",
        swatch(PASSIVE_JOINT_RGBA, f"passive joint(s): {passive}"),
        swatch(PASSIVE_LINK_RGBA, "link driven by a passive joint"),
        swatch(EE_PATH_RGB, "end-effector path"),
    ]
    if replay.joints("locked"):
        rows.append(
            swatch(LOCKED_JOINT_RGBA, "locked joint(s): " + ", ".join(map(str, replay.joints("locked"))))
        )
    for t0, _, modes in replay.mode_segments()[1:]:
        changed = ", ".join(
            f"joint {k} {m}" for k, m in modes.items() if replay.modes_at(t0 - 1e-9).get(k) != m
        )
        rows.append(f"event at t = {t0:.4g} s: {html.escape(changed)} (colours follow the modes)")
    if replay.ee_desired_path() is not None:
        rows.append(swatch(DESIRED_PATH_RGB, "desired path"))
    rows.append(swatch(COM_RGB, "centre of mass"))
    if replay.status < 0:
        rows.append(f"<b>stopped early</b> (status {replay.status}): {html.escape(replay.message[:200])}")
    return "<br>".join(rows)


def replay_html(robot: Robot, result: Any, fps: float = 30, *, speed: float = 1.0) -> str:
    """The self-contained replay page (see the module docstring) as a string."""
    import meshcat
    from meshcat.animation import Animation

    for name, value in (("fps", fps), ("speed", speed)):
        if not (isinstance(value, (int, float, np.number)) and np.isfinite(value) and value > 0):
            raise InvalidArgumentError(name, value, "a finite number > 0")
    replay = as_replay(result)
    check_fits(robot, replay)
    mode_joints = replay.mode_joints()
    start = replay.modes_at(float(replay.t[0]))
    passive = [k for k in replay.joints("passive") if start.get(k, "free") == "free"]
    locked = [*replay.joints("locked"), *(k for k, m in start.items() if m == "locked")]
    scene = ArmScene(robot, passive, locked, mode_joints)
    title = f"fsjf: {replay.metadata.get('scenario') or Path(replay.source).stem}"
    vis = meshcat.Visualizer(window=_Recorder(title, _legend(robot, replay)))
    scene.draw(vis, replay)
    times, qs = resample(replay, fps, speed)
    scene.show(vis, qs[0])
    variants = scene.mode_nodes()
    for path, (joint, mode) in variants.items():
        vis[path].set_property("visible", start.get(joint) == mode)
    animation = Animation(default_framerate=fps)
    shown: dict[str, bool] = {}
    for frame, q in enumerate(qs):
        modes = replay.modes_at(float(times[frame])) if variants else {}
        with animation.at_frame(vis, frame) as frame_vis:
            for path, matrix in scene.transforms(q).items():
                frame_vis[path].set_transform(matrix)
            for path, (joint, mode) in variants.items():  # the joint's colour follows its mode
                visible = modes.get(joint) == mode
                if shown.get(path) != visible or frame == len(qs) - 1:
                    frame_vis[path].set_property("visible", "boolean", visible)
                    shown[path] = visible
    vis.set_animation(animation, play=True, repetitions=1)
    return vis.static_html()


def write_replay_html(
    robot: Robot, result: Any, html_path: str | Path, fps: float = 30, *, speed: float = 1.0
) -> Path:
    """Write the self-contained, offline HTML replay of a result (plays from ``file://``).

    Args:
        robot: the robot the result belongs to (e.g. :func:`robot_for_result`).
        result: a result ``.npz`` path, a ``SimulationResult``, or a mapping with ``t`` (N,),
            ``q`` (N, nq) and ``metadata``.
        html_path: output file; its directory must exist.
        fps: animation frames per second of playback [1/s].
        speed: simulation seconds per second of playback [s/s].

    Returns:
        The path written.

    Raises:
        InvalidArgumentError: a missing output directory, or a bad ``fps``/``speed``.
        ResultFileError: a result that is bad or does not fit ``robot`` (another robot name,
            another base mass or inertia, another nq).

    Example::

        write_replay_html(robot_for_result("out/run/result.npz"), "out/run/result.npz", "replay.html")
    """
    html_path = check_output_dir(html_path)
    return atomic_write_text(html_path, replay_html(robot, result, fps, speed=speed))
