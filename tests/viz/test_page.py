"""fsjf.viz.page: the replay page is small, self-contained and written atomically; and
``fsjf view --html`` with good and bad options."""

from __future__ import annotations

import json
import re
import time

import pytest
from browser_util import run_fsjf, write_result_40s

from fsjf.errors import InvalidArgumentError, ResultFileError
from fsjf.viz.page import replay_html, write_replay_html
from fsjf.viz.replay_data import load_replay


@pytest.fixture(scope="module")
def result_40s(tmp_path_factory, ssrms_light):
    """40 s at 30 fps of the SSRMS arm (100 kg base), joint 4 passive, with a desired path."""
    return write_result_40s(tmp_path_factory.mktemp("viz"), ssrms_light)


EXTERNAL = re.compile(
    r"""(?:\b(?:src|href|action|poster)\s*=\s*["']?\s*(?:https?:)?//)"""
    r"""|(?:url\(\s*["']?\s*(?:https?:)?//)|(?:@import)|(?:fetch\(\s*["']https?:)|(?:<link\b)|(?:<script[^>]*\bsrc=)""",
    re.IGNORECASE,
)


def external_references(text: str) -> list[str]:
    """Everything in a page that a browser would fetch from the network."""
    return [m.group(0) for m in EXTERNAL.finditer(text)]


def test_external_reference_detector():
    assert external_references('<img src="https://x.org/a.png">') and external_references("<link rel=x>")
    assert external_references("<script src='//cdn/x.js'></script>") and external_references("url(http://a)")
    assert not external_references('var ns = "http://www.w3.org/1999/xhtml";')


def test_replay_html_40s_is_small_self_contained_and_atomic(result_40s, ssrms_light, tmp_path):
    start = time.perf_counter()
    out = write_replay_html(ssrms_light, result_40s, tmp_path / "replay.html", fps=30)
    elapsed = time.perf_counter() - start
    size = out.stat().st_size
    text = out.read_text(encoding="utf-8")
    print(f"replay.html: 40 s at 30 fps -> {size / 1e6:.2f} MB in {elapsed:.2f} s")
    assert size < 5e6
    assert external_references(text) == []
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]  # no temporary file left
    with pytest.raises(InvalidArgumentError, match="existing directory"):
        write_replay_html(ssrms_light, result_40s, tmp_path / "nope" / "replay.html")


def test_replay_html_accepts_arrays_and_result_objects(result_40s, ssrms_light):
    replay = load_replay(result_40s)
    short = {"t": replay.t[:31], "q": replay.q[:31], "metadata": json.dumps(replay.metadata)}

    class Result:  # like fsjf.sim.simulate.SimulationResult
        t, q, metadata = short["t"], short["q"], replay.metadata

    page_a = replay_html(ssrms_light, short)
    page_b = replay_html(ssrms_light, Result())
    assert len(page_a) == pytest.approx(len(page_b), rel=0.01)
    with pytest.raises(ResultFileError, match="nq = 14"):
        replay_html(ssrms_light, {"t": short["t"], "q": short["q"][:, :9]})


def test_fsjf_view_html_cli(result_40s, tmp_path):
    proc = run_fsjf("view", result_40s, "--html", tmp_path / "replay.html", "--fps", "15")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("wrote ") and "MB" in proc.stdout
    assert (tmp_path / "replay.html").stat().st_size < 5e6


def test_replay_html_reports_an_early_stop_and_checks_fps(result_40s, ssrms_light):
    replay = load_replay(result_40s)
    stopped = {"t": replay.t[:10], "q": replay.q[:10], "metadata": replay.metadata, "status": -1}
    stopped["message"] = "passive joint 4 hit its limit"
    assert "stopped early</b> (status -1): passive joint 4 hit its limit" in replay_html(ssrms_light, stopped)
    with pytest.raises(InvalidArgumentError, match="fps"):
        replay_html(ssrms_light, replay, fps=0)


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--html", "/no/such/dir/replay.html"], "a path in an existing directory"),
        (["--speed", "0"], "--speed='0' is not allowed"),
        (["--fps", "x"], "--fps='x' is not allowed"),
    ],
)
def test_fsjf_view_bad_options_one_line_exit_2(result_40s, extra, needle):
    proc = run_fsjf("view", result_40s, *extra)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and needle in proc.stderr and "Traceback" not in proc.stderr


def test_replay_refuses_a_robot_with_another_base(result_40s, ssrms_light, ssrms, tmp_path):
    """The result is for the 100 kg base: drawing it on the 1e6 kg robot would put the
    centre of mass (and every coupling) of another body on screen."""
    out = tmp_path / "wrong.html"
    with pytest.raises(ResultFileError, match="base of 100.0 kg"):
        write_replay_html(ssrms, result_40s, out)
    assert not out.exists()
    from fsjf.robot.model import load_robot

    other = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 150.0])  # same mass, other I_0
    with pytest.raises(ResultFileError, match="I_0"):
        write_replay_html(other, result_40s, out)
    assert write_replay_html(ssrms_light, result_40s, out) == out
