"""Helpers for the viewer tests: synthetic result files, headless Chromium screenshots and
pixel counts in the robot's colours.  Also a small tool for the README picture::

    .venv/bin/python tests/browser_util.py RESULT.npz|replay.html picture.png [--time 12] [--size 640x400]

Chromium comes from Debian (``.ci/install-browser.sh``, run here when /usr/bin/chromium is
missing); the browser tests fail, never skip, when it cannot be had.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
INSTALLER = REPO / ".ci" / "install-browser.sh"
#: Headless flags seen to render WebGL here (``--use-gl=swiftshader`` alone draws a blank
#: page).  The proxy and resolver rules make every non-loopback fetch fail: pages must work
#: offline.
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--hide-scrollbars",
    "--proxy-server=http://127.0.0.1:9",
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
)

#: The robot's colours in the viewer (URDF materials of robots/ssrms.urdf and the passive
#: joint highlights of fsjf.viz.scene), RGB in [0, 1].
ROBOT_COLOURS = {
    "base": (0.85, 0.65, 0.13),
    "link": (0.55, 0.60, 0.70),
    "joint": (0.20, 0.35, 0.75),
    "passive_joint": (0.90, 0.10, 0.08),
    "passive_link": (1.00, 0.55, 0.05),
}


# -- result files ------------------------------------------------------------------------------
def write_result_npz(
    path,
    robot,
    *,
    duration_s: float = 40.0,
    fps: float = 30.0,
    passive=(4,),
    locked=None,
    metadata=None,
    q=None,
) -> Path:
    """A result ``.npz`` in fsjf.sim.simulate's format: joints swinging sinusoidally about the
    paper's configuration, the base drifting, ``duration_s`` at ``fps`` samples per second."""
    from fsjf.robot.state import make_configuration

    t = np.arange(int(round(duration_s * fps)) + 1) / fps
    if q is None:
        index = [k - 1 for k in robot.joint_numbers]
        centre = np.radians([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0])[index]
        amp = np.radians([40.0, 25.0, 30.0, 35.0, 25.0, 30.0, 60.0])[index]
        phase = np.arange(7.0)[index]
        q = np.array(
            [
                make_configuration(
                    robot,
                    centre + amp * np.sin(2 * np.pi * ti / 20.0 + phase),
                    [0.2 * np.sin(ti / 10.0), 0.0, 0.0],
                    [0.0, 0.0, 0.1 * ti / max(duration_s, 1e-9)],
                )
                for ti in t
            ]
        )
    locked = dict(locked or {})
    active = [k for k in range(1, robot.n_joints + 1) if k not in passive and k not in locked]
    meta = {
        "robot": robot.source,
        "base_mass_kg": robot.base_mass_kg,
        "base_inertia_kg_m2": np.asarray(robot.base_inertia_kg_m2).tolist(),
        "partition": {"passive": list(passive), "active": active, "locked": sorted(locked)},
        "locked_angles_rad": {str(k): v for k, v in locked.items()},
        "scenario": "synthetic swing",
    }
    meta.update(metadata or {})
    nv = robot.nv
    np.savez(
        path,
        t=t,
        q=q,
        v=np.zeros((len(t), nv)),
        tau=np.zeros((len(t), nv)),
        status=np.array(0),
        message=np.array("synthetic"),
        metadata=np.array(json.dumps(meta)),
    )
    return Path(path)


def write_result_40s(folder, robot) -> Path:
    """``folder/result.npz``: 40 s at 30 fps of ``robot``, joint 4 passive, with a desired path."""
    metadata = {"ee_desired_path_m": [[6.0, 4.0, 5.0], [5.0, 2.0, 6.0]]}
    return write_result_npz(Path(folder) / "result.npz", robot, metadata=metadata)


def run_fsjf(*argv, **kwargs) -> subprocess.CompletedProcess:
    """``python -m fsjf ARGV...`` to the end, its output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", "fsjf", *map(str, argv)], capture_output=True, text=True, check=False, **kwargs
    )


# -- Chromium -----------------------------------------------------------------------------------
def chromium() -> Path:
    """Path of headless Chromium, installed with ``.ci/install-browser.sh`` when missing.

    Raises RuntimeError (a test failure, not a skip) when it cannot be installed.
    """
    if not CHROMIUM.exists():
        proc = subprocess.run(["bash", str(INSTALLER)], capture_output=True, text=True, check=False)
        if proc.returncode != 0 or not CHROMIUM.exists():
            raise RuntimeError(
                f"the browser tests need {CHROMIUM}; {INSTALLER} failed "
                f"(status {proc.returncode}): {proc.stderr.strip()[-500:]}"
            )
    return CHROMIUM


def screenshot(
    url: str,
    png_path,
    *,
    size: tuple[int, int] = (1280, 800),
    budget_ms: int = 3000,
    timeout_s: float = 90.0,
    attempts: int = 3,
) -> Path:
    """Load ``url`` in a fresh headless Chromium and save a ``size`` PNG after ``budget_ms``
    of virtual time (the page's clocks, so animations, advance by that much).

    A Chromium that has not finished within ``timeout_s`` is killed and started again with a
    fresh profile, up to ``attempts`` times: alone a page takes 3-14 s here, but with the
    other test worker busy one start in a full ``-n 2`` run once hung past 60 s, and the
    next start of the same page finished; on a slow CI machine two starts of one page both
    passed 90 s, hence three attempts.  The timeout guards against a hang; it measures
    nothing."""
    png_path = Path(png_path)
    for attempt in range(1, attempts + 1):
        profile = tempfile.mkdtemp(prefix="fsjf-chromium-")
        args = _chromium_args(
            profile, size, f"--virtual-time-budget={int(budget_ms)}", f"--screenshot={png_path}", url
        )
        proc = subprocess.Popen(
            args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
        try:
            _, err = proc.communicate(timeout=timeout_s)
            break
        except subprocess.TimeoutExpired as exc:
            if attempt == attempts:
                raise RuntimeError(
                    f"chromium did not finish {url} within {timeout_s} s, {attempts} times"
                ) from exc
        finally:
            _kill_group(proc)
            shutil.rmtree(profile, ignore_errors=True)
    if proc.returncode != 0 or not png_path.is_file() or png_path.stat().st_size == 0:
        raise RuntimeError(f"chromium made no screenshot of {url} (status {proc.returncode}): {err[-800:]}")
    return png_path


@contextlib.contextmanager
def open_page(url: str, size: tuple[int, int] = (640, 400)):
    """A headless Chromium showing ``url`` for the duration of the ``with`` block."""
    profile = tempfile.mkdtemp(prefix="fsjf-chromium-")
    args = _chromium_args(profile, size, "--remote-debugging-port=0", url)  # the port keeps it running
    proc = subprocess.Popen(
        args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    try:
        yield proc
    finally:
        _kill_group(proc)
        shutil.rmtree(profile, ignore_errors=True)


def _chromium_args(profile: str, size: tuple[int, int], *extra: str) -> list[str]:
    """Command line of a headless Chromium (:data:`FLAGS`) with its own profile and window size."""
    return [
        str(chromium()),
        *FLAGS,
        f"--user-data-dir={profile}",
        f"--window-size={size[0]},{size[1]}",
        *extra,
    ]


def _kill_group(proc: subprocess.Popen) -> None:
    """Stop ``proc`` and the helpers it started in its own session (zygote, GPU process)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()


def file_url(path, fragment: str = "") -> str:
    url = Path(path).resolve().as_uri()
    return f"{url}#{fragment}" if fragment else url


# -- processes and ports -------------------------------------------------------------------------
def listening_addresses(port: int) -> list[str]:
    """IPv4/IPv6 addresses with a socket LISTENing on ``port`` (from /proc/net/tcp*)."""
    out = []
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(name).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            address, port_hex = local.split(":")
            if state == "0A" and int(port_hex, 16) == port:
                out.append(address)
    return out


def port_open(port: int) -> bool:
    with socket.socket() as sock:
        sock.settimeout(0.5)
        return sock.connect_ex(("127.0.0.1", port)) == 0


def process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    status = Path(f"/proc/{pid}/status")
    return not (status.exists() and "State:\tZ" in status.read_text())


def wait_gone(pid: int, port: int, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and (process_alive(pid) or port_open(port)):
        time.sleep(0.05)
    assert not process_alive(pid), f"meshcat server {pid} outlived fsjf view"
    assert not port_open(port) and listening_addresses(port) == []


# -- pixels -------------------------------------------------------------------------------------
def load_rgb(png_path) -> np.ndarray:
    """(H, W, 3) float RGB in [0, 1]."""
    from PIL import Image

    with Image.open(png_path) as image:
        return np.asarray(image.convert("RGB"), dtype=float) / 255.0


def colour_masks(png_path, colours=None, tol: float = 0.06) -> dict[str, np.ndarray]:
    """``{name: (H, W) bool}``: pixels that are a shade ``s * rgb`` (0.3 < s < 1.4) of each
    colour, within ``tol``.  The viewer's background and grid are grey, so they match none."""
    pixels = load_rgb(png_path)
    out = {}
    for name, rgb in (colours or ROBOT_COLOURS).items():
        c = np.asarray(rgb, dtype=float)
        shade = pixels @ c / (c @ c)
        residual = np.linalg.norm(pixels - shade[..., None] * c, axis=-1)
        out[name] = (residual < tol) & (shade > 0.3) & (shade < 1.4)
    return out


def robot_mask(png_path) -> np.ndarray:
    """(H, W) bool: pixels in any of the robot's colours."""
    return np.any(list(colour_masks(png_path).values()), axis=0)


def robot_pixel_counts(png_path) -> dict[str, int]:
    return {name: int(mask.sum()) for name, mask in colour_masks(png_path).items()}


# -- the README picture -----------------------------------------------------------------------------
def save_viewer_png(source, png_path, *, time_s: float = 0.0, size=(640, 400), legend: bool = True) -> Path:
    """Save a PNG of the replay page of ``source`` (a result ``.npz`` or a replay ``.html``)
    at ``time_s`` seconds of playback."""
    source = Path(source)
    with tempfile.TemporaryDirectory(prefix="fsjf-png-") as tmp:
        page = source
        if source.suffix != ".html":
            from fsjf import viz

            replay = viz.load_replay(source)
            page = viz.write_replay_html(viz.robot_for_result(replay), replay, Path(tmp) / "replay.html")
        fragment = f"t={time_s:g}" + ("" if legend else "&legend=0")
        return screenshot(file_url(page, fragment), png_path, size=tuple(size), budget_ms=2000)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="PNG of the fsjf replay page (headless Chromium)")
    parser.add_argument("source", help="result .npz or replay .html")
    parser.add_argument("png", help="output PNG")
    parser.add_argument("--time", type=float, default=0.0, help="playback time [s] (default 0)")
    parser.add_argument("--size", default="640x400", help="WIDTHxHEIGHT in pixels (default 640x400)")
    parser.add_argument("--no-legend", action="store_true")
    args = parser.parse_args(argv)
    width, height = (int(x) for x in args.size.lower().split("x"))
    path = save_viewer_png(
        args.source, args.png, time_s=args.time, size=(width, height), legend=not args.no_legend
    )
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(REPO))
    sys.exit(main())
