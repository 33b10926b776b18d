"""fsjf.viz and ``fsjf view`` without a browser: result files, the scene, the replay HTML,
the live server's lifetime, and bad input (one-line errors, exit status 2)."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import meshcat
import numpy as np
import pinocchio as pin
import pytest
from browser_util import listening_addresses, port_open, process_alive, wait_gone, write_result_npz

from fsjf import viz
from fsjf.errors import InvalidArgumentError, ResultFileError
from fsjf.model import load_robot


@pytest.fixture(scope="module")
def result_40s(tmp_path_factory, ssrms_light):
    """40 s at 30 fps of the SSRMS arm (100 kg base), joint 4 passive, with a desired path."""
    path = tmp_path_factory.mktemp("viz") / "result.npz"
    return write_result_npz(
        path, ssrms_light, metadata={"ee_desired_path_m": [[6.0, 4.0, 5.0], [5.0, 2.0, 6.0]]}
    )


def _run(*argv, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "fsjf", *map(str, argv)], capture_output=True, text=True, check=False, **kwargs
    )


# -- result files ------------------------------------------------------------------------------
def test_load_replay_reads_the_format(result_40s, ssrms_light):
    replay = viz.load_replay(result_40s)
    assert replay.t.shape == (1201,) and replay.q.shape == (1201, ssrms_light.nq)
    assert replay.joints("passive") == (4,) and replay.joints("locked") == ()
    assert replay.ee_desired_path().shape == (2, 3)
    robot = viz.robot_for_result(replay)
    assert robot.base_mass_kg == pytest.approx(100.0)
    np.testing.assert_allclose(robot.base_inertia_kg_m2, np.diag([100.0] * 3))


def test_top_level_partition_keys_are_read_too(tmp_path, ssrms):
    path = write_result_npz(tmp_path / "r.npz", ssrms, duration_s=1, passive=(2,))
    data = dict(np.load(path))
    meta = json.loads(str(data["metadata"]))
    meta.update(meta.pop("partition"))  # fsjf.simulate's current layout: passive/active/locked at top level
    data["metadata"] = np.array(json.dumps(meta))
    np.savez(path, **data)
    assert viz.load_replay(path).joints("passive") == (2,)


def _damage(path: Path, how: str, robot) -> Path:
    if how == "missing":
        path.unlink()
    elif how == "truncated":
        path.write_bytes(path.read_bytes()[:400])
    elif how == "garbage":
        path.write_bytes(b"not a result at all\n" * 10)
    elif how == "npy":
        with path.open("wb") as fh:
            np.save(fh, np.zeros(3))
    else:
        data = dict(np.load(path))
        if how == "no_metadata":
            del data["metadata"]
        elif how == "narrow_q":
            data["q"] = data["q"][:, :10]
        elif how == "nan":
            data["q"][3, 9] = np.nan
        elif how == "pickled":
            data["metadata"] = np.array([{"a": 1}], dtype=object)
        elif how == "bad_json":
            data["metadata"] = np.array("{not json")
        elif how == "locked_without_angle":
            meta = json.loads(str(data["metadata"]))
            meta["partition"]["locked"] = [4]
            data["metadata"] = np.array(json.dumps(meta))
        elif how == "unknown_robot":
            meta = json.loads(str(data["metadata"]))
            meta["robot"] = "/nowhere/nobot.urdf"
            data["metadata"] = np.array(json.dumps(meta))
        np.savez(path, **data)
    return path


BAD = [
    ("missing", "no such file"),
    ("truncated", "corrupt .npz file"),
    ("garbage", "not an .npz (zip) archive"),
    ("npy", "a single .npy array"),
    ("no_metadata", "missing keys ['metadata']"),
    ("narrow_q", "q has 10 columns but robot 'ssrms.urdf' has nq = 14"),
    ("nan", "NaN or inf (first at sample 3)"),
    ("pickled", "corrupt .npz file"),
    ("bad_json", "metadata is not JSON"),
    ("locked_without_angle", "locks joints [4] but locked_angles_rad"),
    ("unknown_robot", "'/nowhere/nobot.urdf' is neither a file here nor a shipped robot"),
]


@pytest.mark.parametrize(("how", "needle"), BAD)
def test_bad_result_files_raise_result_file_error(tmp_path, ssrms, how, needle):
    path = _damage(write_result_npz(tmp_path / "r.npz", ssrms, duration_s=1), how, ssrms)
    with pytest.raises(ResultFileError, match=re.escape(needle)) as info:
        viz.robot_for_result(viz.load_replay(path))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("how", "needle"), [b for b in BAD if b[0] in ("missing", "truncated", "narrow_q")])
def test_fsjf_view_bad_input_one_line_exit_2(tmp_path, ssrms, how, needle):
    path = _damage(write_result_npz(tmp_path / "r.npz", ssrms, duration_s=1), how, ssrms)
    proc = _run("view", path, "--html", tmp_path / "out.html")
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith("fsjf view: error: cannot use result file") and needle in lines[0]
    assert not (tmp_path / "out.html").exists()


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--html", "/no/such/dir/replay.html"], "a path in an existing directory"),
        (["--speed", "0"], "--speed='0' is not allowed"),
        (["--fps", "x"], "--fps='x' is not allowed"),
    ],
)
def test_fsjf_view_bad_options_one_line_exit_2(result_40s, extra, needle):
    proc = _run("view", result_40s, *extra)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and needle in proc.stderr and "Traceback" not in proc.stderr


def test_robot_for_result_builds_locked_and_named_robots(tmp_path):
    locked = load_robot(locked={4: 0.3})
    path = write_result_npz(tmp_path / "r.npz", locked, duration_s=1, passive=(1,), locked={4: 0.3})
    robot = viz.robot_for_result(path)
    assert robot.locked == {4: 0.3} and robot.nq == 13
    data = dict(np.load(path))
    meta = json.loads(str(data["metadata"]))
    meta["robot"] = "ssrms"  # a shipped robot by name
    data["metadata"] = np.array(json.dumps(meta))
    np.savez(path, **data)
    assert viz.robot_for_result(path).nq == 13
    with pytest.raises(ResultFileError, match="nq = 14"):
        viz.check_fits(load_robot(), path)


def test_resample_hits_the_samples_and_keeps_unit_quaternions(result_40s):
    replay = viz.load_replay(result_40s)
    times, qs = viz.resample(replay, fps=30)
    assert times.shape == (1201,)
    np.testing.assert_allclose(qs, replay.q, atol=1e-12)
    times, qs = viz.resample(replay, fps=10, speed=4.0)
    assert len(times) == 101 and times[-1] == pytest.approx(40.0)
    np.testing.assert_allclose(np.linalg.norm(qs[:, 3:7], axis=1), 1.0)


# -- the scene -------------------------------------------------------------------------------
def test_geometry_matches_pinocchio_placements(ssrms_light, rng):
    """Each meshcat object's world placement (joint node x child offset) puts its axis (y
    for meshcat cylinders) on the URDF geometry's z axis, per pin.updateGeometryPlacements."""
    scene = viz.ArmScene(ssrms_light, passive=(4,))
    q = pin.randomConfiguration(ssrms_light.model, -np.ones(ssrms_light.nq), np.ones(ssrms_light.nq))
    q[3:7] /= np.linalg.norm(q[3:7])
    nodes = scene.transforms(q)
    gdata = scene.geom_model.createData()
    pin.updateGeometryPlacements(scene.model, scene.data, scene.geom_model, gdata, q)
    assert scene.geom_model.ngeoms == 18
    for k, obj in enumerate(scene.geom_model.geometryObjects):
        geometry, offset = viz._meshcat_geometry(obj)
        world = nodes[scene._joint_path(obj.parentJoint)] @ obj.placement.homogeneous @ offset
        expected = gdata.oMg[k].homogeneous
        np.testing.assert_allclose(world[:3, 3], expected[:3, 3], atol=1e-12)
        if isinstance(geometry, meshcat.geometry.Cylinder):
            np.testing.assert_allclose(world[:3, 1], expected[:3, 2], atol=1e-12)
            assert geometry.height == pytest.approx(2 * obj.geometry.halfLength)
        else:
            np.testing.assert_allclose(world[:3, :3], expected[:3, :3], atol=1e-12)
            assert geometry.lengths == pytest.approx([1.2, 1.2, 1.2])


def test_passive_joint_is_highlighted_and_locked_housing_grey():
    robot = load_robot(locked={6: 0.1})
    scene = viz.ArmScene(robot, passive=(4,), locked=(6,))
    colours = dict(zip((o.name for o in scene.geom_model.geometryObjects), scene._colours(), strict=True))
    assert colours["link4_0"] == viz.PASSIVE_JOINT_RGBA  # housing of joint 4
    assert colours["link4_1"] == colours["link4_2"] == viz.PASSIVE_LINK_RGBA
    assert colours["link6_0"] == viz.LOCKED_JOINT_RGBA
    assert colours["link3_0"] == pytest.approx((0.2, 0.35, 0.75, 1.0))  # URDF fsjf_joint
    assert colours["link3_1"] == pytest.approx((0.55, 0.60, 0.70, 1.0))  # URDF fsjf_link
    assert colours["base_0"] == pytest.approx((0.85, 0.65, 0.13, 1.0))  # URDF fsjf_base


def test_triad_and_com_nodes_follow_pinocchio(ssrms_light, rng):
    scene = viz.ArmScene(ssrms_light)
    q = pin.neutral(ssrms_light.model)
    q[7:] = rng.uniform(-np.pi, np.pi, ssrms_light.nq - 7)
    nodes = scene.transforms(q)
    ee = scene.model.frames[ssrms_light.ee_frame_id]
    triad = nodes[scene._joint_path(ee.parentJoint)] @ ee.placement.homogeneous
    data = ssrms_light.model.createData()
    pin.framesForwardKinematics(ssrms_light.model, data, q)
    np.testing.assert_allclose(triad, data.oMf[ssrms_light.ee_frame_id].homogeneous, atol=1e-12)
    np.testing.assert_allclose(scene.ee_positions(q[None])[0], triad[:3, 3], atol=1e-12)
    np.testing.assert_allclose(
        nodes["fsjf/com"][:3, 3], pin.centerOfMass(ssrms_light.model, data, q), atol=1e-12
    )


def test_camera_sees_every_point(rng):
    points = rng.uniform(-1, 1, (200, 3)) * [6.0, 3.0, 2.0] + [1.0, 0.0, 0.5]
    eye = viz.camera_position(points)
    forward = -eye / np.linalg.norm(eye)
    right = np.cross(forward, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = points - eye
    depth = rel @ forward
    half = np.tan(np.radians(viz.CAMERA_FOV_DEG) / 2)
    assert (depth > 0).all()
    assert (np.abs(rel @ right) / depth <= half).all() and (np.abs(rel @ up) / depth <= half).all()


# -- the replay HTML ----------------------------------------------------------------------------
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
    out = viz.write_replay_html(ssrms_light, result_40s, tmp_path / "replay.html", fps=30)
    elapsed = time.perf_counter() - start
    size = out.stat().st_size
    text = out.read_text(encoding="utf-8")
    print(f"replay.html: 40 s at 30 fps -> {size / 1e6:.2f} MB in {elapsed:.2f} s")
    assert size < 5e6
    assert external_references(text) == []
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    assert [p.name for p in tmp_path.iterdir()] == ["replay.html"]  # no temporary file left
    with pytest.raises(InvalidArgumentError, match="existing directory"):
        viz.write_replay_html(ssrms_light, result_40s, tmp_path / "nope" / "replay.html")


def test_replay_html_accepts_arrays_and_result_objects(result_40s, ssrms_light):
    replay = viz.load_replay(result_40s)
    short = {"t": replay.t[:31], "q": replay.q[:31], "metadata": json.dumps(replay.metadata)}

    class Result:  # like fsjf.simulate.SimulationResult
        t, q, metadata = short["t"], short["q"], replay.metadata

    page_a = viz.replay_html(ssrms_light, short)
    page_b = viz.replay_html(ssrms_light, Result())
    assert len(page_a) == pytest.approx(len(page_b), rel=0.01)
    with pytest.raises(ResultFileError, match="nq = 14"):
        viz.replay_html(ssrms_light, {"t": short["t"], "q": short["q"][:, :9]})


def test_fsjf_view_html_cli(result_40s, tmp_path):
    proc = _run("view", result_40s, "--html", tmp_path / "replay.html", "--fps", "15")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("wrote ") and "MB" in proc.stdout
    assert (tmp_path / "replay.html").stat().st_size < 5e6


# -- the live server: loopback only, and gone afterwards ------------------------------------------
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
    viewer = viz.LiveViewer()
    pid, port = viewer.pid, viewer.port
    assert port_open(port)
    viewer.close()
    viewer.close()
    wait_gone(pid, port, timeout_s=1.0)


def test_replay_html_reports_an_early_stop_and_checks_fps(result_40s, ssrms_light):
    replay = viz.load_replay(result_40s)
    stopped = {"t": replay.t[:10], "q": replay.q[:10], "metadata": replay.metadata, "status": -1}
    stopped["message"] = "passive joint 4 hit its limit"
    assert "stopped early</b> (status -1): passive joint 4 hit its limit" in viz.replay_html(
        ssrms_light, stopped
    )
    with pytest.raises(InvalidArgumentError, match="fps"):
        viz.replay_html(ssrms_light, replay, fps=0)
