"""fsjf.viz.replay_data: reading and checking result files, their robot, resampling; and
``fsjf view`` on bad result files (one-line errors, exit status 2)."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from browser_util import run_fsjf, write_result_40s, write_result_npz

from fsjf.errors import ResultFileError
from fsjf.robot.model import load_robot
from fsjf.viz.replay_data import check_fits, load_replay, resample, robot_for_result


@pytest.fixture(scope="module")
def result_40s(tmp_path_factory, ssrms_light):
    """40 s at 30 fps of the SSRMS arm (100 kg base), joint 4 passive, with a desired path."""
    return write_result_40s(tmp_path_factory.mktemp("viz"), ssrms_light)


def test_load_replay_reads_the_format(result_40s, ssrms_light):
    replay = load_replay(result_40s)
    assert replay.t.shape == (1201,) and replay.q.shape == (1201, ssrms_light.nq)
    assert replay.joints("passive") == (4,) and replay.joints("locked") == ()
    assert replay.ee_desired_path().shape == (2, 3)
    robot = robot_for_result(replay)
    assert robot.base_mass_kg == pytest.approx(100.0)
    np.testing.assert_allclose(robot.base_inertia_kg_m2, np.diag([100.0] * 3))


def test_top_level_partition_keys_are_read_too(tmp_path, ssrms):
    path = write_result_npz(tmp_path / "r.npz", ssrms, duration_s=1, passive=(2,))
    data = dict(np.load(path))
    meta = json.loads(str(data["metadata"]))
    meta.update(
        meta.pop("partition")
    )  # fsjf.sim.simulate's current layout: passive/active/locked at top level
    data["metadata"] = np.array(json.dumps(meta))
    np.savez(path, **data)
    assert load_replay(path).joints("passive") == (2,)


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
        robot_for_result(load_replay(path))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("how", "needle"), [b for b in BAD if b[0] in ("missing", "truncated", "narrow_q")])
def test_fsjf_view_bad_input_one_line_exit_2(tmp_path, ssrms, how, needle):
    path = _damage(write_result_npz(tmp_path / "r.npz", ssrms, duration_s=1), how, ssrms)
    proc = run_fsjf("view", path, "--html", tmp_path / "out.html")
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith("fsjf view: error: cannot use result file") and needle in lines[0]
    assert not (tmp_path / "out.html").exists()


def test_robot_for_result_builds_locked_and_named_robots(tmp_path):
    locked = load_robot(locked={4: 0.3})
    path = write_result_npz(tmp_path / "r.npz", locked, duration_s=1, passive=(1,), locked={4: 0.3})
    robot = robot_for_result(path)
    assert robot.locked == {4: 0.3} and robot.nq == 13
    data = dict(np.load(path))
    meta = json.loads(str(data["metadata"]))
    meta["robot"] = "ssrms"  # a shipped robot by name
    data["metadata"] = np.array(json.dumps(meta))
    np.savez(path, **data)
    assert robot_for_result(path).nq == 13
    with pytest.raises(ResultFileError, match="nq = 14"):
        check_fits(load_robot(), path)


def test_resample_hits_the_samples_and_keeps_unit_quaternions(result_40s):
    replay = load_replay(result_40s)
    times, qs = resample(replay, fps=30)
    assert times.shape == (1201,)
    np.testing.assert_allclose(qs, replay.q, atol=1e-12)
    times, qs = resample(replay, fps=10, speed=4.0)
    assert len(times) == 101 and times[-1] == pytest.approx(40.0)
    np.testing.assert_allclose(np.linalg.norm(qs[:, 3:7], axis=1), 1.0)


def _arm_result(tmp_path, name: str, **meta) -> Path:
    """A 1 s result file of the example-robot-data arm ``name`` at rest, as fsjf.sim.simulate
    writes it (metadata ``robot`` is a path on another machine)."""
    import pinocchio as pin

    robot = load_robot(name)
    t = np.linspace(0.0, 1.0, 11)
    q = np.tile(pin.neutral(robot.model), (len(t), 1))
    metadata = {
        "robot": f"/elsewhere/{Path(robot.source).name}",
        "robot_name": robot.name,
        "ee_frame": robot.ee_frame,
        "base_mass_kg": robot.base_mass_kg,
        "base_inertia_kg_m2": np.asarray(robot.base_inertia_kg_m2).tolist(),
        "passive": [2],
        "active": [k for k in range(1, robot.n_joints + 1) if k != 2],
        "locked": [],
        "locked_angles_rad": {},
        **meta,
    }
    path = tmp_path / f"{name}.npz"
    zeros = np.zeros((len(t), robot.nv))
    np.savez(path, t=t, q=q, v=zeros, tau=zeros, status=np.array(0), message=np.array(""),
             metadata=np.array(json.dumps(metadata)))  # fmt: skip
    return path


@pytest.mark.parametrize("name", ["panda", "ur5"])
def test_robot_for_result_uses_robot_name_and_ee_frame(tmp_path, name):
    robot = robot_for_result(_arm_result(tmp_path, name))
    assert robot.name == name and robot.ee_frame == load_robot(name).ee_frame


def test_robot_for_result_ee_frame_override(tmp_path):
    path = _arm_result(tmp_path, "panda", ee_frame="panda_link8")
    assert robot_for_result(path).ee_frame == "panda_link8"
    assert robot_for_result(path, ee_frame="panda_hand").ee_frame == "panda_hand"
    proc = run_fsjf("view", path, "--ee-frame", "panda_link7", "--html", tmp_path / "p.html")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "p.html").stat().st_size > 1e5


def test_result_of_another_robot_is_refused(tmp_path, ssrms):
    path = _arm_result(tmp_path, "panda")
    needle = "result was computed for robot 'panda', not 'ssrms'"
    with pytest.raises(ResultFileError, match=re.escape(needle)):
        robot_for_result(path, urdf=ssrms.source)
    with pytest.raises(ResultFileError, match=re.escape(needle)):
        check_fits(ssrms, path)  # same nq (14): the names decide
    proc = run_fsjf("view", path, "--robot", ssrms.source, "--html", tmp_path / "out.html")
    assert proc.returncode == 2 and needle in proc.stderr, proc.stderr
    assert robot_for_result(path, urdf=load_robot("panda").source).name == "panda"  # its URDF by path


def test_joint_names_in_metadata_must_match(tmp_path):
    panda = load_robot("panda")
    good = _arm_result(tmp_path, "panda", joint_names=list(panda.joint_names))
    assert robot_for_result(good).joint_names == panda.joint_names
    bad = _arm_result(tmp_path, "panda", joint_names=["a", "b", "c", "d", "e", "f", "g"])
    with pytest.raises(ResultFileError, match="result's joints"):
        robot_for_result(bad)


@pytest.mark.parametrize("base", [None, "paper-light"])
def test_robot_for_result_rebuilds_a_base_with_welded_links(tmp_path, base):
    """ur5's base body includes a link welded to the root: rebuilding it from the base
    body's totals would count that link twice (8 kg instead of 4); the recorded override
    rebuilds the same model."""
    from fsjf.coupling.terms import mass_matrix
    from fsjf.robot.state import make_configuration
    from fsjf.sim.results import save_result
    from fsjf.sim.simulate import simulate_torque

    robot = load_robot("ur5", base=base)
    q0 = make_configuration(robot, joint_angles_deg=[0, -60, 60, 0, 30, 0])
    run = simulate_torque(robot, [2], q0, np.zeros(robot.nv), (0.0, 0.2), lambda t, q, v: {1: 0.1})
    rebuilt = robot_for_result(save_result(tmp_path / "ur5.npz", run))
    assert rebuilt.model.inertias[1].mass == pytest.approx(robot.model.inertias[1].mass, rel=1e-12)
    assert np.allclose(mass_matrix(rebuilt, q0), mass_matrix(robot, q0), rtol=1e-12, atol=1e-12)


# -- results that travel: the URDF's path, digest and text in the result ---------------------
def _inertial(mass: float, z: float) -> str:
    return (
        f'<inertial><origin xyz="0 0 {z}"/><mass value="{mass}"/>'
        '<inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.02"/></inertial>'
    )


def _joint(name: str, parent: str, child: str, z: float, axis: str) -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 {z}"/><axis xyz="{axis}"/>'
        '<limit lower="-3" upper="3" effort="50" velocity="2"/></joint>'
    )


#: A 3-joint arm on a 50 kg base; link 2 is drawn with a mesh file next to the URDF.
ARM3 = f"""<?xml version="1.0"?>
<robot name="arm3">
  <link name="base">{_inertial(50.0, 0.0)}<visual><geometry><box size="0.5 0.5 0.5"/></geometry></visual></link>
  <link name="l1">{_inertial(3.0, 0.25)}<visual><geometry><cylinder radius="0.05" length="0.5"/></geometry></visual></link>
  <link name="l2">{_inertial(2.0, 0.25)}<visual><geometry><mesh filename="meshes/part.stl"/></geometry></visual></link>
  <link name="l3">{_inertial(1.0, 0.1)}</link>
  {_joint("j1", "base", "l1", 0.3, "0 0 1")}
  {_joint("j2", "l1", "l2", 0.5, "0 1 0")}
  {_joint("j3", "l2", "l3", 0.5, "0 1 0")}
</robot>
"""
STL = "solid p\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nendsolid p\n"


@pytest.fixture
def travelling(tmp_path, monkeypatch):
    """``(result path, robot, URDF path)``: 0.2 s of ARM3 (joint 2 passive, joint 1 driven),
    run with the URDF given by a relative path as on the command line (``--robot robots/arm3.urdf``)."""
    from fsjf.robot.state import make_configuration
    from fsjf.sim.results import save_result
    from fsjf.sim.simulate import simulate_torque

    folder = tmp_path / "robots"
    (folder / "meshes").mkdir(parents=True)
    (folder / "meshes" / "part.stl").write_text(STL)
    (folder / "arm3.urdf").write_text(ARM3)
    monkeypatch.chdir(tmp_path)
    robot = load_robot("robots/arm3.urdf")
    q0 = make_configuration(robot, [0.3, -0.4, 0.5])
    run = simulate_torque(robot, [2], q0, np.zeros(robot.nv), (0.0, 0.2), lambda t, q, v: {1: 0.5, 3: -0.2})
    (tmp_path / "results").mkdir()
    path = save_result(tmp_path / "results" / "result.npz", run)
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")  # the path as typed means nothing here
    return path.resolve(), robot, folder / "arm3.urdf"


def _same_model(a, b, q):
    """Same joints (count, names, numbers), masses, mass matrix and forward kinematics
    (every frame's world pose and the ee pose) at ``q``."""
    import pinocchio as pin

    from fsjf.coupling.terms import mass_matrix
    from fsjf.robot.summary import ee_pose_world

    assert (a.nq, a.nv, a.name, a.ee_frame) == (b.nq, b.nv, b.name, b.ee_frame)
    assert a.model.njoints == b.model.njoints and a.joint_names == b.joint_names
    assert a.joint_numbers == b.joint_numbers
    assert a.model.njoints == 1 + 1 + 3  # universe, free flyer, the 3 arm joints
    assert [i.mass for i in a.model.inertias] == [i.mass for i in b.model.inertias]
    np.testing.assert_array_equal(mass_matrix(a, q), mass_matrix(b, q))
    pose_a, pose_b = ee_pose_world(a, q), ee_pose_world(b, q)
    np.testing.assert_allclose(pose_a.translation, pose_b.translation, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pose_a.rotation, pose_b.rotation, rtol=0, atol=1e-12)
    assert np.linalg.norm(pose_a.translation - q[:3]) > 0.5  # q is not a trivial pose: the arm reaches out
    for robot in (a, b):
        pin.framesForwardKinematics(robot.model, robot.data, q)
    assert [f.name for f in a.model.frames] == [f.name for f in b.model.frames]
    for fa, fb in zip(a.data.oMf, b.data.oMf, strict=True):
        np.testing.assert_allclose(fa.homogeneous, fb.homogeneous, rtol=0, atol=1e-12)


def test_a_result_plays_from_another_directory_and_after_its_urdf_is_gone(travelling):
    from fsjf.viz.scene import ArmScene
    from fsjf.viz.stored_urdf import REBUILT_NOTE

    path, robot, urdf = travelling
    q = load_replay(path).q[-1]
    here = robot_for_result(path)  # from the recorded absolute path
    assert Path(here.source).samefile(urdf) and not any(n.startswith(REBUILT_NOTE) for n in here.notes)
    _same_model(here, robot, q)
    assert ArmScene(here).skipped == []  # the mesh is found next to the URDF
    shutil.rmtree(urdf.parent)
    rebuilt = robot_for_result(path)  # from the URDF text stored in the result
    assert any(n.startswith(REBUILT_NOTE) for n in rebuilt.notes)
    _same_model(rebuilt, robot, q)
    scene = ArmScene(rebuilt, passive=(2,))  # the mesh is gone: drawn without it
    assert scene.skipped == ["l2: meshes/part.stl (not found)"] and scene.geom_model.ngeoms == 2


def test_a_urdf_edited_since_the_run_is_refused_unless_forced(travelling):
    path, robot, urdf = travelling
    urdf.write_text(ARM3.replace('<mass value="2.0"/>', '<mass value="2.5"/>'))
    with pytest.raises(ResultFileError, match="changed since the run") as info:
        robot_for_result(path)
    message = str(info.value)
    digests = re.findall(r"SHA-256 ([0-9a-f]{12})\.\.\. now, ([0-9a-f]{12})\.\.\. in the run", message)
    assert digests and digests[0][0] != digests[0][1] and "--force" in message and "\n" not in message
    forced = robot_for_result(path, force=True)  # the file as it is now
    assert [i.mass for i in forced.model.inertias][3] == 2.5 != robot.model.inertias[3].mass
    with pytest.raises(ResultFileError, match="changed since the run"):
        robot_for_result(path, urdf=str(urdf))  # an explicit URDF is checked too


def test_a_result_written_before_the_urdf_was_stored_still_loads(travelling, tmp_path):
    path, robot, urdf = travelling
    data = dict(np.load(path))
    meta = json.loads(str(data["metadata"]))
    del meta["urdf_sha256"], meta["urdf_text"]
    meta["robot"] = "../robots/arm3.urdf"  # as typed then, relative to the result file's folder
    data["metadata"] = np.array(json.dumps(meta))
    old = tmp_path / "results" / "old.npz"
    np.savez(old, **data)
    _same_model(robot_for_result(old), robot, load_replay(old).q[0])
    urdf.write_text(ARM3.replace('<mass value="2.0"/>', '<mass value="2.5"/>'))
    assert robot_for_result(old).model.inertias[3].mass == 2.5  # no digest: nothing to compare


def test_fsjf_view_plays_a_travelled_result_and_refuses_an_edited_urdf(travelling, tmp_path, capsys):
    from fsjf.cli.main import main

    path, robot, urdf = travelling
    shutil.rmtree(urdf.parent)
    assert main(["view", str(path), "--html", str(tmp_path / "gone.html")]) == 0
    err = capsys.readouterr().err
    assert "rebuilt from the URDF text stored in the result" in err
    assert (tmp_path / "gone.html").stat().st_size > 1e5
    urdf.parent.mkdir()
    urdf.write_text(ARM3.replace('<mass value="3.0"/>', '<mass value="3.5"/>'))
    assert main(["view", str(path), "--html", str(tmp_path / "edited.html")]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "changed since the run" in lines[0] and "--force" in lines[0], lines
    assert str(urdf) in lines[0] and str(path) in lines[0], lines  # names the URDF and the result
    assert not (tmp_path / "edited.html").exists()
    assert main(["view", str(path), "--html", str(tmp_path / "edited.html"), "--force"]) == 0
    assert (tmp_path / "edited.html").is_file()


def test_a_stored_urdf_text_that_does_not_match_its_digest_is_refused(travelling, tmp_path):
    """The URDF file is gone and the stored text was altered (not the text of the run): refused,
    not rebuilt into another robot."""
    path, robot, urdf = travelling
    shutil.rmtree(urdf.parent)
    data = dict(np.load(path))
    meta = json.loads(str(data["metadata"]))
    meta["urdf_text"] = meta["urdf_text"].replace('<mass value="2.0"/>', '<mass value="2.5"/>')
    data["metadata"] = np.array(json.dumps(meta))
    tampered = tmp_path / "results" / "tampered.npz"
    np.savez(tampered, **data)
    with pytest.raises(ResultFileError, match="does not match its SHA-256"):
        robot_for_result(tampered)


def test_no_result_is_refused_naming_what_is_allowed(ssrms, tmp_path):
    from fsjf.errors import InvalidArgumentError
    from fsjf.viz import write_replay_html

    with pytest.raises(InvalidArgumentError, match=r"result=None is not allowed: expected a result file"):
        write_replay_html(ssrms, None, tmp_path / "replay.html")
    assert not (tmp_path / "replay.html").exists()
