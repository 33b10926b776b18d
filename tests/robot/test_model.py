"""The Pinocchio model: masses, gravity, M, the centroidal map, overrides and locked joints."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from conftest import mass_matrix, random_state, rnea_mass_matrix

from fsjf.errors import (
    FrameNotFoundError,
    InvalidInertiaError,
    InvalidMassError,
    JointNumberError,
    RobotFileError,
)
from fsjf.robot.model import load_robot
from fsjf.robot.state import base_rotation, make_configuration

TABLE_2_LINK_MASSES = [42.5, 42.5, 70, 70, 42.5, 42.5, 42.5]


def test_structure(ssrms):
    assert ssrms.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert (ssrms.nq, ssrms.nv) == (14, 13)
    assert ssrms.joint_numbers == (1, 2, 3, 4, 5, 6, 7)
    assert ssrms.joint_names == tuple(f"joint{i}" for i in range(1, 8))
    assert ssrms.model.frames[ssrms.ee_frame_id].name == "ee"
    np.testing.assert_array_equal(ssrms.model.gravity.linear, np.zeros(3))


def test_total_mass_is_sum_of_table_2(ssrms, ssrms_light):
    assert ssrms.total_mass_kg() == pytest.approx(1e6 + sum(TABLE_2_LINK_MASSES), rel=1e-15)
    assert ssrms_light.total_mass_kg() == pytest.approx(100 + sum(TABLE_2_LINK_MASSES), rel=1e-15)


def test_base_override_sets_mass_and_inertia(ssrms_light):
    body = ssrms_light.model.inertias[1]
    assert body.mass == pytest.approx(100.0)
    np.testing.assert_allclose(body.lever, 0.0, atol=1e-12)
    np.testing.assert_allclose(body.inertia, 100.0 * np.eye(3), atol=1e-9)


def test_full_inertia_override():
    inertia = np.array([[120.0, 5.0, -3.0], [5.0, 100.0, 2.0], [-3.0, 2.0, 90.0]])
    robot = load_robot(base_mass_kg=50.0, base_inertia_kg_m2=inertia)
    np.testing.assert_allclose(robot.model.inertias[1].inertia, inertia, atol=1e-9)


def test_mass_matrix_symmetric_positive_definite(ssrms_light, rng):
    """M is SPD; its symmetry is checked on RNEA's columns, which nothing symmetrizes
    (mass_matrix fills CRBA's lower triangle from the upper one), and M equals them."""
    for _ in range(20):
        q, _ = random_state(ssrms_light, rng)
        m = mass_matrix(ssrms_light, q)
        cols = rnea_mass_matrix(ssrms_light, q)
        np.testing.assert_allclose(cols, cols.T, rtol=0, atol=1e-12 * np.abs(m).max())
        np.testing.assert_allclose(m, cols, rtol=0, atol=1e-12 * np.abs(m).max())
        assert np.linalg.eigvalsh(m).min() > 0


def test_centroidal_map_equals_base_rows_of_M(ssrms_light, rng):
    """Two routes to the momentum matrix: Ag = X* M[:6, :] (base frame -> world at the CoM)."""
    robot = ssrms_light
    for _ in range(20):
        q, _ = random_state(robot, rng)
        m = mass_matrix(robot, q)
        ag = pin.computeCentroidalMap(robot.model, robot.data, q)
        com = robot.data.com[0]
        rot = base_rotation(q)
        offset = q[:3] - com  # from the CoM to the base origin
        skew = pin.skew(offset)
        change = np.block([[rot, np.zeros((3, 3))], [skew @ rot, rot]])
        np.testing.assert_allclose(ag, change @ m[:6, :], rtol=0, atol=1e-9 * np.abs(ag).max())


def test_locked_model_is_principal_subblock(ssrms_light, rng):
    full = ssrms_light
    for locked_set in ([4, 7], [2], [1, 3, 6]):
        theta = rng.uniform(-np.pi, np.pi, 7)
        locked = {k: theta[k - 1] for k in locked_set}
        reduced = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100, 100, 100], locked=locked)
        assert reduced.nv == 13 - len(locked_set)
        assert reduced.joint_numbers == tuple(k for k in range(1, 8) if k not in locked_set)
        np.testing.assert_array_equal(reduced.model.gravity.linear, np.zeros(3))
        rpy = rng.uniform(-1, 1, 3)
        q_full = make_configuration(full, theta, [0.3, -0.2, 0.1], rpy)
        q_red = make_configuration(
            reduced, theta[[k - 1 for k in reduced.joint_numbers]], [0.3, -0.2, 0.1], rpy
        )
        idx = list(range(6)) + [full.v_index(k) for k in reduced.joint_numbers]
        np.testing.assert_allclose(
            mass_matrix(reduced, q_red),
            mass_matrix(full, q_full)[np.ix_(idx, idx)],
            rtol=1e-12,
            atol=1e-9,
        )
        pin.framesForwardKinematics(full.model, full.data, q_full)
        pin.framesForwardKinematics(reduced.model, reduced.data, q_red)
        np.testing.assert_allclose(
            reduced.data.oMf[reduced.ee_frame_id].homogeneous,
            full.data.oMf[full.ee_frame_id].homogeneous,
            atol=1e-12,
        )
        # the kept joints sit in order after the base in q and v, at their own angles
        kept = reduced.joint_numbers
        assert [reduced.v_index(k) for k in kept] == list(range(6, reduced.nv))
        np.testing.assert_array_equal(q_red[[reduced.q_index(k) for k in kept]], theta[[k - 1 for k in kept]])


def test_bad_inputs():
    with pytest.raises(InvalidMassError, match="base_mass_kg"):
        load_robot(base_mass_kg=-1.0)
    with pytest.raises(InvalidMassError):
        load_robot(base_mass_kg=float("nan"))
    with pytest.raises(InvalidInertiaError, match="positive definite"):
        load_robot(base_inertia_kg_m2=[1.0, -1.0, 1.0])
    with pytest.raises(JointNumberError, match=r"1\.\.7"):
        load_robot(locked={8: 0.0})
    with pytest.raises(RobotFileError, match="no such file"):
        load_robot("/nonexistent/arm.urdf")
    with pytest.raises(FrameNotFoundError, match="tool0"):
        load_robot(ee_frame="tool0")


def test_malformed_urdf(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(RobotFileError):
        load_robot(bad)


@pytest.mark.slow  # builds and installs a wheel: ~5 s; make test-slow (and .ci/run) runs it
def test_default_urdf_ships_as_package_data(tmp_path):
    """A regular (non-editable) install finds the SSRMS URDF inside the installed package."""
    target = tmp_path / "site"
    repo = __import__("pathlib").Path(__file__).resolve().parents[2]
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(repo),
        ],
        check=True,
        capture_output=True,
    )
    code = (
        "import fsjf, fsjf.robot.model as m; p = m.default_urdf_path(); "
        f"assert str(p).startswith({str(target)!r}), p; r = fsjf.load_robot(); "
        "import fsjf.cli; fsjf.cli.get_argument_parser(); print(r.nv)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env={"PYTHONPATH": str(target), "XDG_CACHE_HOME": os.environ["XDG_CACHE_HOME"]},  # not ~/.cache
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "13"


def test_a_catalogue_default_ee_frame_that_is_missing_is_an_error(monkeypatch):
    """A catalogue entry whose ee frame does not exist must not fall back to the tree's leaf."""
    from fsjf.robot import catalog

    if catalog.example_robot_data_dir() is None:
        pytest.skip("example-robot-data is not installed")
    relative, _ = catalog.EXAMPLE_ROBOTS["ur5"]
    monkeypatch.setitem(catalog.EXAMPLE_ROBOTS, "ur5", (relative, "tool9"))
    with pytest.raises(FrameNotFoundError, match="tool9"):
        load_robot("ur5")
