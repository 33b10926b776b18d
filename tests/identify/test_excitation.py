"""The excitation motion: its series against the closed form and finite differences, rest at
0 and T, the sampled extremes against a fine grid, the seeded draw inside its bounds (one bound
active per joint), check_excitation's refusals, and the computed-torque tracker on the nominal
model (exact tracking, the closed-form error decay, zero momentum)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state

from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import active_elimination
from fsjf.errors import FsjfError, InvalidArgumentError
from fsjf.identify.excitation import Excitation, ExcitationTracker, check_excitation, draw_excitation
from fsjf.robot.limits import JointLimits
from fsjf.scenarios.joint_inputs import initial_configuration
from fsjf.scenarios.spec import load_scenario
from fsjf.sim.simulate import simulate_torque

DEG = math.radians(1.0)
#: The sampled grid of Excitation.extremes: 64 samples per period of the top harmonic.
SAMPLES_PER_PERIOD = 64


@pytest.fixture(scope="module")
def case(ssrms_light):
    """(light-base SSRMS, joint 1 passive, pd-regulate's q0): joint 2 at -170 deg and joint 6
    at 170 deg, 10 deg from the ends of their +-180 deg ranges."""
    scenario = load_scenario("pd-regulate")
    q0 = initial_configuration(ssrms_light, scenario)
    assert np.degrees(q0[[ssrms_light.q_index(2), ssrms_light.q_index(6)]]) == pytest.approx([-170.0, 170.0])
    assert ssrms_light.limits.position_range_rad(2) == pytest.approx((-math.pi, math.pi))
    return ssrms_light, Partition.for_robot(ssrms_light, scenario.passive), q0


def with_limits(robot, *, velocity=None, lower=None, upper=None):
    """A copy of ``robot`` whose limits have ``{joint: value}`` replaced [rad/s, rad]."""
    lim = robot.limits
    arrays = [np.array(a) for a in (lim.lower_rad, lim.upper_rad, lim.velocity_rad_s)]
    for array, given in zip(arrays, (lower, upper, velocity), strict=True):
        for joint, value in (given or {}).items():
            array[lim.index(joint)] = value
    limits = JointLimits.create(lim.joint_numbers, lim.joint_names, lim.joint_types, *arrays, lim.effort_Nm)
    return dataclasses.replace(robot, limits=limits)


def sampling_slack(excitation: Excitation) -> tuple[np.ndarray, np.ndarray]:
    """(angle, rate) (a,): how far the true extremes can lie beyond the sampled ones.  At an
    interior maximum f' = 0 and the nearest sample is within d/2 (d the sample spacing), so by
    Taylor the gap is <= max|f''| d^2 / 8; f'' is bounded by sum_h |a_h| (h omega_0)^k, k = 2
    for the angle and 3 for the rate."""
    d = excitation.duration_s / (SAMPLES_PER_PERIOD * excitation.harmonics)
    omega = 2.0 * math.pi / excitation.duration_s * np.arange(1, excitation.harmonics + 1)
    a = np.abs(excitation.amplitudes_rad)
    return (a * omega**2).sum(axis=1) * d**2 / 8.0, (a * omega**3).sum(axis=1) * d**2 / 8.0


def fine_grid(excitation: Excitation, factor: int = 16) -> np.ndarray:
    return np.linspace(0.0, excitation.duration_s, factor * SAMPLES_PER_PERIOD * excitation.harmonics + 1)


def one_line(err: pytest.ExceptionInfo) -> str:
    text = str(err.value)
    assert "\n" not in text and isinstance(err.value, FsjfError)
    return text


# -- the series -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sample_excitation():
    rng = np.random.default_rng(11)
    return Excitation((2, 3, 4), rng.uniform(-1.0, 1.0, 3), rng.uniform(-0.2, 0.2, (3, 4)), 12.0)


def test_series_is_the_cosine_sum_and_its_derivatives(sample_excitation):
    ex = sample_excitation
    t = np.linspace(0.0, ex.duration_s, 301)
    angle, rate, acc = ex.series(t)
    assert angle.shape == rate.shape == acc.shape == (301, 3)
    omega0 = 2.0 * math.pi / ex.duration_s
    expected = np.tile(ex.start_rad, (t.size, 1))
    for j in range(3):
        for h in range(1, 5):
            expected[:, j] += ex.amplitudes_rad[j, h - 1] * (1.0 - np.cos(h * omega0 * t))
    assert np.abs(angle - expected).max() < 1e-14
    # central differences: truncation f''' s^2 / 6, f''' bounded by sum |a_h| (h omega_0)^3
    # (the rate) or ^4 (the acceleration); rounding ~ 2 eps |f| / s
    s = 1e-4
    plus, minus = ex.series(t[1:-1] + s), ex.series(t[1:-1] - s)
    omega = omega0 * np.arange(1, 5)
    a = np.abs(ex.amplitudes_rad)
    for k, (derivative, power) in enumerate(((rate, 3), (acc, 4))):
        bound = (a * omega**power).sum(axis=1) * s**2 / 6.0 + 4e-16 * np.abs(plus[k]).max() / s
        assert np.all(np.abs((plus[k] - minus[k]) / (2.0 * s) - derivative[1:-1]) <= bound)
        assert bound.max() < 1e-6 * np.abs(derivative).max()  # the check is not vacuous


def test_it_starts_and_ends_at_rest_and_holds_the_start_outside(sample_excitation):
    ex = sample_excitation
    angle, rate, acc = ex.series(np.array([0.0, ex.duration_s]))
    assert np.abs(angle - ex.start_rad).max() < 1e-14
    assert np.abs(rate).max() < 1e-14
    omega = 2.0 * math.pi / ex.duration_s * np.arange(1, 5)
    assert np.allclose(acc, ex.amplitudes_rad @ omega**2, rtol=1e-12, atol=0.0)  # a jump at 0 and T
    for t in (-1.0, -1e-9, ex.duration_s + 1e-9, 100.0):
        held = ex.reference(t)
        assert np.array_equal(held[0], ex.start_rad) and not held[1].any() and not held[2].any()
    for t in (0.0, 3.3, ex.duration_s):
        inside = ex.reference(t)
        for got, want in zip(inside, ex.series(np.array([t])), strict=True):
            assert np.array_equal(got, want[0])
    # one harmonic: the peak 2a at T/2, the peak rate a omega_0 at T/4
    one = Excitation((5,), [0.3], [[0.1]], 8.0)
    assert one.reference(4.0)[0] == pytest.approx([0.5], abs=1e-15)
    assert one.reference(2.0)[1] == pytest.approx([0.1 * 2.0 * math.pi / 8.0], rel=1e-14)


def test_extremes_bound_the_series_on_a_fine_grid(sample_excitation):
    ex = sample_excitation
    ext = ex.extremes()
    angle, rate, _ = ex.series(fine_grid(ex))
    slack_angle, slack_rate = sampling_slack(ex)
    assert np.all(slack_angle < 1.3e-3 * np.abs(ex.amplitudes_rad).sum(axis=1))  # (2 pi / 64)^2 / 8 * ...
    eps = 1e-14
    # the sampled grid is a subset of the fine one: sampled <= fine <= sampled + slack
    assert np.all(angle.max(axis=0) >= ext["highest_rad"] - eps)
    assert np.all(angle.max(axis=0) <= ext["highest_rad"] + slack_angle + eps)
    assert np.all(angle.min(axis=0) <= ext["lowest_rad"] + eps)
    assert np.all(angle.min(axis=0) >= ext["lowest_rad"] - slack_angle - eps)
    peak = np.abs(rate).max(axis=0)
    assert np.all(peak >= ext["peak_rate_rad_s"] - eps) and np.all(
        peak <= ext["peak_rate_rad_s"] + slack_rate + eps
    )


def test_an_excitation_is_validated_and_read_only():
    start, amplitudes = np.array([0.1, 0.2]), np.array([[0.01, 0.02], [0.03, 0.04]])
    ex = Excitation((2, 3), start, amplitudes, 5.0)
    start[0], amplitudes[0, 0] = 9.0, 9.0
    assert ex.start_rad[0] == 0.1 and ex.amplitudes_rad[0, 0] == 0.01 and ex.harmonics == 2
    with pytest.raises(ValueError):
        ex.start_rad[0] = 1.0
    for bad in (
        dict(duration_s=0.0),
        dict(duration_s=-1.0),
        dict(start_rad=[0.1]),
        dict(amplitudes_rad=np.zeros((2, 0))),
        dict(amplitudes_rad=[[np.nan, 0.0], [0.0, 0.0]]),
    ):
        kwargs = dict(joints=(2, 3), start_rad=[0.1, 0.2], amplitudes_rad=np.zeros((2, 2)), duration_s=5.0)
        kwargs.update(bad)
        with pytest.raises(InvalidArgumentError) as err:
            Excitation(**kwargs)
        assert next(iter(bad)) in one_line(err)


# -- the draw ---------------------------------------------------------------------------------


def test_draw_is_seeded(case):
    robot, part, q0 = case
    a = draw_excitation(robot, part, q0, np.random.default_rng(5))
    b = draw_excitation(robot, part, q0, np.random.default_rng(5))
    c = draw_excitation(robot, part, q0, np.random.default_rng(6))
    assert np.array_equal(a.amplitudes_rad, b.amplitudes_rad)
    assert not np.allclose(a.amplitudes_rad, c.amplitudes_rad)
    assert a.joints == tuple(part.active) == (2, 3, 4, 5, 6, 7)
    assert np.array_equal(a.start_rad, q0[[robot.q_index(j) for j in part.active]])
    assert a.amplitudes_rad.shape == (6, 3) and a.duration_s == 15.0
    # a uniform draw in [-1, 1] / h, then one factor > 0 per joint
    raw = np.random.default_rng(5).uniform(-1.0, 1.0, (6, 3)) / np.arange(1, 4)
    factor = a.amplitudes_rad / raw
    assert np.all(factor > 0.0) and np.allclose(factor, factor[:, :1], rtol=1e-12, atol=0.0)


@pytest.mark.parametrize(
    "rate, limited",
    [(0.05, False), (0.3, True)],
    ids=["default bounds", "joint 4 limited to 0.02 rad/s"],
)
def test_draw_stays_in_its_bounds_with_one_of_them_active(case, rate, limited):
    robot, part, q0 = case
    if limited:
        robot = with_limits(robot, velocity={4: 0.02})
    excursion, margin, duration = 20.0 * DEG, 1.0 * DEG, 15.0
    lower = np.array([robot.limits.position_range_rad(j)[0] for j in part.active])
    upper = np.array([robot.limits.position_range_rad(j)[1] for j in part.active])
    rate_limit = np.minimum(rate, robot.limits.velocity_rad_s[[robot.limits.index(j) for j in part.active]])
    active_kinds = set()
    for seed in range(4):
        bounds = dict(max_rate_rad_s=rate, max_excursion_rad=excursion, range_margin_rad=margin)
        ex = draw_excitation(robot, part, q0, np.random.default_rng(seed), duration_s=duration, **bounds)
        check_excitation(robot, ex)  # the draw stays 1e-9 inside its bounds: never refused by an ulp
        s = ex.start_rad
        # the true motion (a fine grid) within the bounds up to the sampling slack
        angle, velocity, _ = ex.series(fine_grid(ex))
        slack_angle, slack_rate = sampling_slack(ex)
        assert np.all(np.abs(angle - s).max(axis=0) <= excursion + slack_angle + 1e-14)
        assert np.all(angle.min(axis=0) >= lower + margin - slack_angle - 1e-14)
        assert np.all(angle.max(axis=0) <= upper - margin + slack_angle + 1e-14)
        assert np.all(np.abs(velocity).max(axis=0) <= rate_limit + slack_rate + 1e-15)
        assert slack_angle.max() < 0.05 * margin  # so the range itself is never left
        # the scale is the largest allowed: on the sampled grid one bound holds with equality
        ext = ex.extremes()
        use = np.array(
            [
                np.maximum(s - ext["lowest_rad"], ext["highest_rad"] - s) / excursion,
                (s - ext["lowest_rad"]) / (s - lower - margin),
                (ext["highest_rad"] - s) / (upper - margin - s),
                ext["peak_rate_rad_s"] / rate_limit,
            ]
        )
        assert np.all(use <= 1.0)
        assert np.allclose(use.max(axis=0), 1.0, rtol=0.0, atol=2e-9)
        active_kinds.update(use.argmax(axis=0).tolist())
        if limited:  # the robot's rate limit, not max_rate_rad_s, bounds joint 4
            assert ext["peak_rate_rad_s"][2] == pytest.approx(0.02, rel=2e-9)
    if limited:  # excursion, range below (joint 2), range above (joint 6) and rate all met
        assert active_kinds == {0, 1, 2, 3}
    else:  # 15 s at 0.05 rad/s: about 7 deg, so the rate binds every joint
        assert active_kinds == {3}


@pytest.mark.parametrize("joint, angle_deg", [(6, 179.5), (2, -179.5), (6, 181.0)])
def test_a_start_within_the_margin_is_refused_naming_the_joint(case, joint, angle_deg):
    robot, part, q0 = case
    q = q0.copy()
    q[robot.q_index(joint)] = math.radians(angle_deg)
    with pytest.raises(InvalidArgumentError) as err:
        draw_excitation(robot, part, q, np.random.default_rng(0), range_margin_rad=1.0 * DEG)
    text = one_line(err)
    assert f"start of joint {joint}" in text and f"{angle_deg:.4g} deg" in text and "[-180, 180]" in text
    # without a margin the inside start is fine
    if abs(angle_deg) < 180.0:
        draw_excitation(robot, part, q, np.random.default_rng(0), range_margin_rad=0.0)


@pytest.mark.parametrize(
    "name, value",
    [
        ("harmonics", 0),
        ("harmonics", -2),
        ("harmonics", 2.5),
        ("harmonics", True),
        ("harmonics", "3"),
        ("max_rate_rad_s", 0.0),
        ("max_rate_rad_s", -0.1),
        ("max_rate_rad_s", math.nan),
        ("max_rate_rad_s", math.inf),
        ("max_excursion_rad", 0.0),
        ("range_margin_rad", -0.01),
        ("duration_s", 0.0),
    ],
)
def test_bad_draw_arguments_are_named(case, name, value):
    robot, part, q0 = case
    with pytest.raises(InvalidArgumentError) as err:
        draw_excitation(robot, part, q0, np.random.default_rng(0), **{name: value})
    assert name in one_line(err)


# -- check_excitation -------------------------------------------------------------------------


def one_joint_motion(case, joint: int, amplitude: float, duration_s: float = 10.0) -> Excitation:
    """One harmonic of ``amplitude`` [rad] on ``joint``, the other active joints still."""
    robot, part, q0 = case
    amplitudes = np.zeros((len(part.active), 1))
    amplitudes[part.active.index(joint), 0] = amplitude
    return Excitation(part.active, q0[[robot.q_index(j) for j in part.active]], amplitudes, duration_s)


@pytest.mark.parametrize("joint, amplitude", [(6, 0.1), (2, -0.1)])
def test_check_refuses_a_motion_leaving_the_range(case, joint, amplitude):
    # 170 deg + 2 * 0.1 rad = 181.5 deg (and -181.5 deg for joint 2)
    robot = case[0]
    with pytest.raises(InvalidArgumentError) as err:
        check_excitation(robot, one_joint_motion(case, joint, amplitude))
    text = one_line(err)
    assert f"excitation of joint {joint}" in text and "joint range [-180, 180] deg" in text
    check_excitation(robot, one_joint_motion(case, joint, amplitude * 0.8))  # 179.2 deg: inside
    # a narrower range set on the robot is the one checked
    narrow = with_limits(robot, lower={4: math.radians(-61.0)}, upper={4: math.radians(-59.0)})
    with pytest.raises(InvalidArgumentError, match=r"excitation of joint 4.*\[-61, -59\] deg"):
        check_excitation(narrow, one_joint_motion(case, 4, 0.01))  # -60 + 1.15 deg


def test_check_refuses_a_rate_beyond_a_finite_limit(case):
    robot, T = case[0], 10.0
    omega0 = 2.0 * math.pi / T
    fast = one_joint_motion(case, 4, 0.03 / omega0, T)  # peak rate a omega_0 = 0.03 rad/s
    check_excitation(robot, fast)  # unbounded rates on the shipped SSRMS
    check_excitation(robot, one_joint_motion(case, 4, 0.05, 0.1))  # 3.1 rad/s, still fine
    limited = with_limits(robot, velocity={4: 0.02})
    with pytest.raises(InvalidArgumentError) as err:
        check_excitation(limited, fast)
    text = one_line(err)
    assert "excitation of joint 4" in text and "0.03 rad/s" in text and "limit 0.02 rad/s" in text
    check_excitation(limited, one_joint_motion(case, 4, 0.019 / omega0, T))


# -- the tracker ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def excitation(case):
    robot, part, q0 = case
    return draw_excitation(robot, part, q0, np.random.default_rng(3))


def test_tracker_without_feedback_is_the_feedforward(case, excitation, rng):
    robot, part, _ = case
    tracker = ExcitationTracker(robot, part, excitation, kp=0.0, kd=0.0, inertia_floor_kg_m2=0.0)
    for t in (0.0, 2.7, 9.1, 15.0, 20.0):
        q, v = random_state(robot, rng)  # anywhere: without feedback the state enters M and C only
        coupling = active_elimination(robot, part, q, v)
        acc_d = excitation.reference(t)[2]
        want = coupling.M_tauA @ acc_d + coupling.C_tauA
        assert np.linalg.norm(tracker(t, q, v) - want) <= 1e-12 * np.linalg.norm(want)
        assert t <= 15.0 or np.array_equal(acc_d, np.zeros(6))  # after T: C_tauA only


@pytest.mark.parametrize("floor", [0.0, 50.0])
def test_tracker_torque_gives_the_commanded_acceleration_through_aba(case, excitation, rng, floor):
    # a second route: the torque, zero on base and passive rows, into Pinocchio's ABA
    robot, part, _ = case
    tracker = ExcitationTracker(robot, part, excitation, kp=4.0, kd=3.0, inertia_floor_kg_m2=floor)
    qi, act = [robot.q_index(j) for j in part.active], part.active_indices
    for t, on_reference in ((1.3, True), (6.2, True), (4.4, False), (11.0, False)):
        q, v = random_state(robot, rng, velocity_scale=0.05)
        angle_d, rate_d, acc_d = excitation.reference(t)
        if on_reference:
            q[qi], v[act] = angle_d, rate_d
        f = 3.0 * (rate_d - v[act]) + 4.0 * (angle_d - q[qi])
        tau = np.zeros(robot.nv)
        tau[act] = tracker(t, q, v)
        acc = pin.aba(robot.model, robot.data, q, v, tau)[act]
        # M_tauA (thetaddot_A - thetaddot_d - f) = J_floor f, J_floor = diag(max(0, floor - M_jj));
        # on the reference f = 0
        m = active_elimination(robot, part, q, v).M_tauA
        j_floor = np.maximum(floor - np.diag(m), 0.0)
        assert floor == 0.0 or j_floor.max() > 0.0  # the floor acts on the wrist (0.05 kg m^2)
        assert np.linalg.norm(m @ (acc - acc_d - f) - j_floor * f) <= 1e-9 * np.linalg.norm(m @ acc)
        if on_reference or floor == 0.0:
            assert np.linalg.norm(acc - acc_d - f) <= 1e-9 * np.linalg.norm(acc)


def momentum_check(robot, result, tol: float) -> None:
    """Total momentum (zero at rest) stays within ``1e4 tol`` along the run: simulate_torque's
    docstring measures a drift of about 1e4 x the tolerance for this arm; the momentum the
    joints carry alone (A_G's joint columns times their rates) shows the test is not vacuous."""
    h = [
        pin.computeCentroidalMomentum(robot.model, robot.data, q, v).vector
        for q, v in zip(result.q, result.v, strict=True)
    ]
    assert np.linalg.norm(h[0]) < 1e-14
    carried = max(
        np.linalg.norm(pin.computeCentroidalMap(robot.model, robot.data, q)[:, 6:] @ v[6:])
        for q, v in zip(result.q, result.v, strict=True)
    )
    assert carried > 10.0 and np.abs(h).max() <= 1e4 * tol


def test_tracker_on_the_nominal_model_tracks_exactly_and_keeps_zero_momentum(case, excitation):
    # default gains and floor (10 kg m^2): with the wrist's nominal inertia 0.053 kg m^2 the
    # error pole is at about kd * 10 / 0.053 ~ 750 1/s, stiff for DOP853, so an implicit method
    robot, part, q0 = case
    tracker = ExcitationTracker(robot, part, excitation)
    t = np.linspace(0.0, 3.0, 31)
    tol = dict(rtol=1e-10, atol=1e-10, method="Radau")
    res = simulate_torque(robot, part, q0, np.zeros(robot.nv), (0.0, 3.0), tracker, t_eval=t, **tol)
    assert res.success
    angle, rate, _ = excitation.series(t)
    assert np.abs(res.q[:, [robot.q_index(j) for j in part.active]] - angle).max() < 1e-6
    assert np.abs(res.v[:, part.active_indices] - rate).max() < 1e-6
    assert np.ptp(res.q[:, robot.q_index(1)]) > 0.5 * DEG  # the passive joint swings
    momentum_check(robot, res, 1e-10)


def test_tracker_error_decays_as_the_closed_form(case, excitation):
    # computed torque on the exact model, J_floor = 0: each joint's error obeys
    # e'' + kd e' + kp e = 0; kp = kd^2 / 4 = 4 is critically damped: e = e0 (1 + 2t) e^-2t
    robot, part, q0 = case
    tracker = ExcitationTracker(robot, part, excitation, kp=4.0, kd=4.0, inertia_floor_kg_m2=0.0)
    e0 = np.array([1.0, -2.0, 1.5, -1.0, 2.0, 1.0]) * 1e-2
    qi, act = [robot.q_index(j) for j in part.active], part.active_indices
    start = q0.copy()
    start[qi] -= e0
    t = np.linspace(0.0, 3.0, 31)
    res = simulate_torque(
        robot, part, start, np.zeros(robot.nv), (0.0, 3.0), tracker, t_eval=t, rtol=1e-10, atol=1e-10
    )
    assert res.success
    angle, rate, _ = excitation.series(t)
    decay, decay_rate = (1.0 + 2.0 * t) * np.exp(-2.0 * t), -4.0 * t * np.exp(-2.0 * t)
    # to 100 x the integrator's tolerance (measured: 4e-11 rad, 9e-11 rad/s)
    assert np.abs(angle - res.q[:, qi] - np.outer(decay, e0)).max() < 1e-8
    assert np.abs(rate - res.v[:, act] - np.outer(decay_rate, e0)).max() < 1e-8
    momentum_check(robot, res, 1e-10)


def test_tracker_refuses_other_joints_and_bad_gains(case, excitation):
    robot, part, q0 = case
    other = Partition.for_robot(robot, [2])  # active 1, 3..7
    with pytest.raises(InvalidArgumentError) as err:
        ExcitationTracker(robot, other, excitation)
    assert "excitation joints" in one_line(err) and "[1, 3, 4, 5, 6, 7]" in str(err.value)
    shuffled = Excitation((3, 2, 4, 5, 6, 7), excitation.start_rad, excitation.amplitudes_rad, 15.0)
    with pytest.raises(InvalidArgumentError, match="excitation joints"):
        ExcitationTracker(robot, part, shuffled)
    for name in ("kp", "kd", "inertia_floor_kg_m2"):
        for bad in (-1.0, math.nan):
            with pytest.raises(InvalidArgumentError, match=name):
                ExcitationTracker(robot, part, excitation, **{name: bad})
