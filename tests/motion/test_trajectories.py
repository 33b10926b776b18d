"""Time profiles, paths and orientation geodesics against closed forms and finite differences."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fsjf.errors import InvalidArgumentError, NonFiniteError
from fsjf.motion.trajectories import (
    PAPER_EQ80_COEFFICIENTS,
    PAPER_EQ80_DURATION_S,
    ArcPath,
    GeodesicOrientation,
    LinePath,
    QuarticSpeedProfile,
    QuinticProfile,
    Trajectory,
    paper_eq80_length,
    quartic_speed_coefficients,
)

PROFILES = [QuarticSpeedProfile, QuinticProfile]


def _central(f, x, h):
    return (np.asarray(f(x + h)) - np.asarray(f(x - h))) / (2.0 * h)


# -- profiles -----------------------------------------------------------------------------
@pytest.mark.parametrize("cls", PROFILES)
def test_profile_end_conditions(cls):
    prof = cls(duration_s=7.5, length=2.25)
    s0, v0, _ = prof(0.0)
    s1, v1, _ = prof(7.5)
    assert s0 == 0.0 and v0 == 0.0
    assert s1 == pytest.approx(2.25, rel=1e-14)
    assert v1 == pytest.approx(0.0, abs=1e-15)
    # monotone in between, and it holds still outside [0, T]
    s, sdot, _ = prof(np.linspace(0.0, 7.5, 101))
    assert np.all(np.diff(s) > 0.0) and np.all(sdot[1:-1] > 0.0)
    assert prof(-1.0) == (0.0, 0.0, 0.0)
    assert prof(9.0) == (pytest.approx(2.25), 0.0, 0.0)


@pytest.mark.parametrize("cls", PROFILES)
def test_profile_derivatives_match_finite_differences(cls):
    prof = cls(duration_s=3.0, length=1.7)
    h = 1e-5
    for t in np.linspace(0.1, 2.9, 9):
        s, sdot, sddot = prof(t)
        # error bound: h^2 |s'''| / 6 (truncation) + eps |s| / h (rounding), ~1e-10 here
        assert sdot == pytest.approx(_central(lambda x: prof(x)[0], t, h), rel=1e-8, abs=1e-9)
        assert sddot == pytest.approx(_central(lambda x: prof(x)[1], t, h), rel=1e-8, abs=1e-9)


def test_quartic_speed_is_eq80_form_and_integrates_to_length():
    big_t, length = 40.0, 3.0
    prof = QuarticSpeedProfile(big_t, length)
    t = np.linspace(0.0, big_t, 41)
    c4, c3, c2 = prof.coefficients
    assert np.allclose(prof(t)[1], c4 * t**4 + c3 * t**3 + c2 * t**2, rtol=1e-12, atol=1e-15)
    k = 30.0 * length / big_t**5
    assert np.allclose(prof(t)[1], k * t**2 * (big_t - t) ** 2, rtol=1e-12, atol=1e-15)
    # integral of the speed over [0, T] by Gauss-Legendre (exact for degree 4)
    nodes, weights = np.polynomial.legendre.leggauss(5)
    tt = 0.5 * big_t * (nodes + 1.0)
    assert 0.5 * big_t * weights @ prof(tt)[1] == pytest.approx(length, rel=1e-13)


def test_quartic_speed_and_quintic_give_the_same_motion():
    t = np.linspace(0.0, 12.0, 50)
    a, b = QuarticSpeedProfile(12.0, 0.8)(t), QuinticProfile(12.0, 0.8)(t)
    for x, y in zip(a, b, strict=True):
        assert np.allclose(x, y, rtol=1e-12, atol=1e-15)


def test_paper_eq80_coefficients_are_reproduced_from_the_implied_length():
    c4p, c3p, c2p = PAPER_EQ80_COEFFICIENTS
    big_t = PAPER_EQ80_DURATION_S
    length = paper_eq80_length()
    # closed form of the integral of the printed polynomial
    assert length == pytest.approx(c4p * big_t**5 / 5 + c3p * big_t**4 / 4 + c2p * big_t**3 / 3, rel=1e-14)
    assert 3.6 < length < 3.7
    c4, c3, c2 = quartic_speed_coefficients(length, big_t)
    # the printed values have 5 significant figures and are slightly inconsistent with one
    # another (c3/c4 = -80.002, c2/c4 = 1600.06), so agreement is to ~1e-4
    assert c4 == pytest.approx(c4p, rel=1e-4)
    assert c3 == pytest.approx(c3p, rel=1e-4)
    assert c2 == pytest.approx(c2p, rel=1e-4)
    # the printed polynomial has the double roots t = 0 and t = T of k t^2 (T - t)^2
    assert c3p / c4p == pytest.approx(-2.0 * big_t, rel=1e-4)
    assert c2p / c4p == pytest.approx(big_t**2, rel=1e-4)


@pytest.mark.parametrize("cls", PROFILES)
@pytest.mark.parametrize(
    "kwargs",
    [
        {"duration_s": 0.0, "length": 1.0},
        {"duration_s": -1.0, "length": 1.0},
        {"duration_s": 1.0, "length": -0.1},
    ],
)
def test_profile_rejects_bad_arguments(cls, kwargs):
    with pytest.raises(InvalidArgumentError):
        cls(**kwargs)


def test_profile_rejects_nan():
    with pytest.raises(NonFiniteError):
        QuinticProfile(float("nan"), 1.0)
    with pytest.raises(NonFiniteError):
        QuinticProfile(1.0, 1.0)(float("inf"))


# -- paths --------------------------------------------------------------------------------
def test_line_path():
    p0, p1 = np.array([1.0, -2.0, 0.5]), np.array([4.0, 2.0, 0.5])
    line = LinePath(p0, p1)
    assert line.length == pytest.approx(5.0)
    p, dp, ddp = line(0.0)
    assert np.allclose(p, p0)
    assert np.allclose(line(5.0)[0], p1)
    assert np.allclose(dp, [0.6, 0.8, 0.0]) and np.allclose(ddp, 0.0)
    assert np.allclose(line(2.5)[0], 0.5 * (p0 + p1))
    with pytest.raises(InvalidArgumentError):
        line(5.1)
    with pytest.raises(NonFiniteError):
        LinePath([0.0, np.nan, 0.0], p1)


def test_zero_length_line_is_still():
    line = LinePath([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    p, dp, _ = line(0.0)
    assert line.length == 0.0 and np.allclose(p, [1, 2, 3]) and np.allclose(dp, 0.0)


ARC_POINTS = [
    ([6.8330, 4.4260, 5.1573], [4.0, 3.0, 5.5], [5.0, 2.0, 6.0]),  # Section 5.1.1, approx. start
    ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]),  # half circle
    ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]),  # three quarters
]


@pytest.mark.parametrize("points", ARC_POINTS)
def test_arc_passes_through_points_with_constant_radius(points):
    arc = ArcPath(*points)
    p0, pm, p1 = (np.asarray(p) for p in points)
    for p in (p0, pm, p1):
        assert np.linalg.norm(p - arc.center) == pytest.approx(arc.radius, rel=1e-12)
    assert np.allclose(arc(0.0)[0], p0, atol=1e-12)
    assert np.allclose(arc(arc.length)[0], p1, atol=1e-12)
    # pm is on the arc between p0 and p1
    s = np.linspace(0.0, arc.length, 20001)
    pts = np.array([arc(x)[0] for x in s])
    assert np.min(np.linalg.norm(pts - pm, axis=1)) < 2 * arc.length / 20000
    assert np.allclose(np.linalg.norm(pts - arc.center, axis=1), arc.radius, rtol=1e-12)
    # the arc stays in the plane of the three points
    assert np.allclose((pts - p0) @ arc.normal, 0.0, atol=1e-10)
    # length is the sum of chords (arc-length parametrized)
    assert np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)) == pytest.approx(arc.length, rel=1e-8)


def test_half_circle_closed_form():
    arc = ArcPath(*ARC_POINTS[1])
    assert np.allclose(arc.center, 0.0, atol=1e-15)
    assert arc.radius == pytest.approx(1.0) and arc.length == pytest.approx(np.pi)
    assert ArcPath(*ARC_POINTS[2]).length == pytest.approx(1.5 * np.pi)


@pytest.mark.parametrize("points", ARC_POINTS)
def test_arc_derivatives(points):
    arc = ArcPath(*points)
    h = 1e-5
    for s in np.linspace(0.1, arc.length - 0.1, 7):
        p, dp, ddp = arc(s)
        assert np.linalg.norm(dp) == pytest.approx(1.0, rel=1e-13)
        assert np.allclose(dp, _central(lambda x: arc(x)[0], s, h), atol=1e-9)
        assert np.allclose(ddp, _central(lambda x: arc(x)[1], s, h), atol=1e-8)
        assert np.linalg.norm(ddp) == pytest.approx(1.0 / arc.radius, rel=1e-12)


@pytest.mark.parametrize(
    "points",
    [
        ([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]),
        ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
    ],
)
def test_arc_rejects_degenerate_points(points):
    with pytest.raises(InvalidArgumentError, match="collinear"):
        ArcPath(*points)


# -- orientation --------------------------------------------------------------------------
def _rotations():
    r0 = pin.rpy.rpyToMatrix(np.array([0.3, -0.5, 1.1]))
    r1 = pin.rpy.rpyToMatrix(np.radians([60.0, -30.0, -90.0]))
    return r0, r1


def test_geodesic_ends_and_constant_speed():
    r0, r1 = _rotations()
    geo = GeodesicOrientation(r0, r1, length=2.5)
    assert np.allclose(geo(0.0)[0], r0, atol=1e-14)
    assert np.allclose(geo(2.5)[0], r1, atol=1e-12)
    # the rotation angle grows linearly: angle(R0^T R(s)) = s / L * angle(R0^T R1)
    total = np.linalg.norm(pin.log3(r0.T @ r1))
    for s in (0.5, 1.0, 2.0):
        assert np.linalg.norm(pin.log3(r0.T @ geo(s)[0])) == pytest.approx(total * s / 2.5, rel=1e-12)


def test_geodesic_angular_velocity_matches_finite_differences():
    r0, r1 = _rotations()
    geo = GeodesicOrientation(r0, r1, length=3.0)
    h = 1e-6
    for s in (0.2, 1.5, 2.8):
        rot, omega = geo(s)
        rdot = _central(lambda x: geo(x)[0], s, h)
        skew = rdot @ rot.T  # [omega]_x in inertial axes
        assert np.allclose(skew, -skew.T, atol=1e-8)
        assert np.allclose([skew[2, 1], skew[0, 2], skew[1, 0]], omega, atol=1e-8)


def test_geodesic_rejects_non_rotations():
    r0, _ = _rotations()
    with pytest.raises(InvalidArgumentError):
        GeodesicOrientation(r0, 2.0 * np.eye(3))
    with pytest.raises(InvalidArgumentError):
        GeodesicOrientation(r0, np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InvalidArgumentError):
        GeodesicOrientation(r0, r0, length=0.0)


# -- combined -----------------------------------------------------------------------------
def test_trajectory_matches_finite_differences_and_ends():
    arc = ArcPath(*ARC_POINTS[0])
    r0, r1 = _rotations()
    traj = Trajectory(arc, QuarticSpeedProfile(40.0, arc.length), GeodesicOrientation(r0, r1))
    start, end = traj(0.0), traj(40.0)
    assert np.allclose(start.position, ARC_POINTS[0][0]) and np.allclose(end.position, ARC_POINTS[0][2])
    assert np.allclose(start.rotation, r0) and np.allclose(end.rotation, r1, atol=1e-12)
    for pt in (start, end):
        assert np.allclose(pt.velocity, 0.0, atol=1e-15) and np.allclose(pt.angular_velocity, 0.0, atol=1e-15)
    h = 1e-4
    for t in (3.0, 17.0, 31.0):
        pt = traj(t)
        assert np.allclose(pt.velocity, _central(lambda x: traj(x).position, t, h), atol=1e-9)
        assert np.allclose(pt.acceleration, _central(lambda x: traj(x).velocity, t, h), atol=1e-9)
        rdot = _central(lambda x: traj(x).rotation, t, h)
        skew = rdot @ pt.rotation.T
        assert np.allclose([skew[2, 1], skew[0, 2], skew[1, 0]], pt.angular_velocity, atol=1e-9)
        assert np.allclose(
            pt.angular_acceleration, _central(lambda x: traj(x).angular_velocity, t, h), atol=1e-9
        )
        # speed along the path is the profile rate: |v| = sdot (arc-length path)
        assert np.linalg.norm(pt.velocity) == pytest.approx(traj.profile(t)[1], rel=1e-12)


def test_trajectory_pure_rotation_and_no_orientation():
    r0, r1 = _rotations()
    still = LinePath([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])
    traj = Trajectory(still, QuinticProfile(5.0, 1.0), GeodesicOrientation(r0, r1))
    assert np.allclose(traj(5.0).rotation, r1, atol=1e-12)
    assert np.allclose(traj(2.0).velocity, 0.0)
    plain = Trajectory(LinePath([0, 0, 0], [1, 0, 0]), QuinticProfile(5.0, 1.0))
    assert plain(2.0).rotation is None
    with pytest.raises(InvalidArgumentError):
        Trajectory(still, QuinticProfile(5.0, 0.0))


def test_paper_eq80_length_is_the_swept_angle_of_the_section_511_arc(ssrms):
    """Eq 80 integrates to the arc's swept angle [rad], not its length [m] (see module docs)."""
    from fsjf.robot.state import make_configuration

    q = make_configuration(ssrms, np.radians([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]))
    pin.framesForwardKinematics(ssrms.model, ssrms.data, q)
    start = ssrms.data.oMf[ssrms.ee_frame_id].translation.copy()
    arc = ArcPath(start, [4.0, 3.0, 5.5], [5.0, 2.0, 6.0])
    assert arc.angle == pytest.approx(paper_eq80_length(), rel=1e-4)
    assert arc.length > 1.5 * paper_eq80_length()
