"""fsjf.viz.live and live ``fsjf view``: the server listens on loopback only and is gone
afterwards, however ``fsjf view`` ends."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

import pytest
from browser_util import listening_addresses, port_open, process_alive, wait_gone, write_result_40s

from fsjf.viz.live import LiveViewer


@pytest.fixture(scope="module")
def result_40s(tmp_path_factory, ssrms_light):
    """40 s at 30 fps of the SSRMS arm (100 kg base), joint 4 passive, with a desired path."""
    return write_result_40s(tmp_path_factory.mktemp("viz"), ssrms_light)


def start_view(result, *extra) -> tuple[subprocess.Popen, int, int]:
    """``fsjf view`` in a subprocess; returns (process, web port, server pid) once it serves."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "fsjf", "view", str(result), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stdout.readline()
    match = re.search(r"at http://127\.0\.0\.1:(\d+)/static/ \(server pid (\d+)\)", line)
    assert match, (line, proc.stderr.read() if proc.poll() is not None else "")
    return proc, int(match.group(1)), int(match.group(2))


def test_fsjf_view_plays_and_leaves_nothing_listening(result_40s):
    proc, port, pid = start_view(result_40s, "--no-wait", "--exit-after-play", "--speed", "40")
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "played 40 s" in out
    wait_gone(pid, port, timeout_s=1.0)


@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_fsjf_view_serves_on_loopback_only_and_stops_on_signal(result_40s, sig, status):
    proc, port, pid = start_view(result_40s, "--no-wait", "--loop", "--speed", "10")
    try:
        assert process_alive(pid) and port_open(port)
        assert set(listening_addresses(port)) == {"0100007F"}  # 127.0.0.1, nothing else
        time.sleep(0.3)
        proc.send_signal(sig)
        proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == status
    wait_gone(pid, port, timeout_s=1.0)


def test_server_exits_when_fsjf_view_is_killed(result_40s):
    proc, port, pid = start_view(result_40s, "--no-wait", "--loop")
    proc.kill()  # no finally, no atexit: the server notices that its parent is gone
    proc.wait()
    wait_gone(pid, port, timeout_s=5.0)


def test_live_viewer_close_is_idempotent():
    viewer = LiveViewer()
    pid, port = viewer.pid, viewer.port
    assert port_open(port)
    viewer.close()
    viewer.close()
    wait_gone(pid, port, timeout_s=1.0)
