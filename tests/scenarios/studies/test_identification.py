"""The identification experiment (:mod:`fsjf.scenarios.studies.identification`): an excitation
on a plant with a 20 kg payload keeps the momentum zero, its telemetry is the run's in the base
frame with the noise asked for, the low-pass filter matches its closed form, whitened rows have
unit noise covariance, and the payload (or every identifiable combination) is recovered.

One 6 s excitation on the paper's light base (joint 1 free) is shared by the module (~3 s)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import rnea_mass_matrix
from scipy.integrate import quad

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.identify.excitation import Excitation, ExcitationTracker
from fsjf.identify.regressor import (
    body_columns,
    parameter_names,
    parameter_vector,
    payload_body,
    stacked_regressor,
    with_parameters,
)
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot
from fsjf.scenarios import load_scenario
from fsjf.scenarios.runner import initial_configuration, scenario_robot
from fsjf.scenarios.studies.identification import (
    ExcitationSettings,
    IdentificationSettings,
    design_excitation,
    identify_run,
    momentum_samples,
    regressor_condition,
    run_excitation,
    smoothed,
    whitened,
)
from fsjf.sim.results import SimulationResult

RATE_HZ = 100.0
IDENTITY_POSE = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def case():
    """The nominal light-base SSRMS, joint 1 free, its plant (a 20 kg payload at the ee, nothing
    else changed), the designed 6 s excitation and its run on the plant."""
    scenario = load_scenario("pd-regulate")
    robot = scenario_robot(
        scenario, None, None, {"base_mass_kg": 100.0, "base_inertia_kg_m2": np.diag([100.0] * 3)}
    )
    partition = Partition.for_robot(robot, [1])
    q0 = initial_configuration(robot, scenario)
    plant = perturb_robot(robot, PlantUncertainty(payload_kg=20.0), np.random.default_rng(0))
    settings = ExcitationSettings(duration_s=6.0, candidates=1)
    columns = body_columns(robot, payload_body(robot))
    excitation, condition = design_excitation(robot, partition, q0, columns, settings)
    run = run_excitation(plant, partition, q0, excitation, robot, settings=settings)
    assert run.success, run.message
    return robot, partition, q0, plant, settings, excitation, condition, run


def momentum(robot, q, v) -> np.ndarray:
    """(6,) Pinocchio's centroidal momentum of ``robot`` at (q, v) [N s, N m s]."""
    h = pin.computeCentroidalMomentum(robot.model, robot.data, q, v)
    return np.concatenate([h.linear, h.angular])


def largest_momentum(robot, run) -> tuple[float, float]:
    """(largest |h| along the run, largest |h| of the joints' motion alone (base twist zeroed))."""
    h = max(np.linalg.norm(momentum(robot, q, v)) for q, v in zip(run.q, run.v, strict=True))
    arm = max(
        np.linalg.norm(momentum(robot, q, np.concatenate([np.zeros(6), v[6:]])))
        for q, v in zip(run.q, run.v, strict=True)
    )
    return h, arm


def true_payload(robot, plant) -> pin.Inertia:
    """The plant's payload in the ee frame: its body minus the nominal one (Pinocchio's route)."""
    cols = body_columns(robot, payload_body(robot))
    added = parameter_vector(plant)[cols] - parameter_vector(robot)[cols]
    frame = robot.model.frames[robot.ee_frame_id]
    return frame.placement.actInv(pin.Inertia.FromDynamicParameters(added))


# --- the run on the plant -------------------------------------------------------------------


def test_the_run_starts_at_rest_and_keeps_the_plants_momentum_zero(case):
    robot, partition, q0, plant, settings, excitation, _, run = case
    assert np.array_equal(run.q[0], q0) and np.all(run.v[0] == 0.0)
    assert np.allclose(run.t, np.arange(601) / RATE_HZ, rtol=0, atol=1e-12)
    h, arm = largest_momentum(plant, run)
    # the joints alone carry ~430 N s (the base cancels it); drift measured 8e-11 N s at rtol 1e-10
    assert arm > 100.0 and h <= 1e-10 * arm
    h_nominal, _ = largest_momentum(robot, run)
    assert h_nominal > 1.0  # the nominal model misses the payload: 4.5 N s measured
    loose = run_excitation(plant, partition, q0, excitation, robot, settings=settings, rtol=1e-6)
    h_loose, arm_loose = largest_momentum(plant, loose)
    assert 1e-10 * arm < h_loose <= 1e-6 * arm_loose  # the drift follows the tolerance asked


def test_the_recorded_torque_is_the_trackers_and_drove_the_plant(case):
    robot, partition, _, plant, settings, excitation, _, run = case
    act = partition.active_indices
    assert run.tau_cmd is not None and run.tau_cmd.shape == (run.t.size, robot.nv)
    assert np.all(np.delete(run.tau_cmd, act, axis=1) == 0.0)  # base rows and the free joint 1
    assert np.array_equal(run.tau, run.tau_cmd)  # no failed joint: what was asked acted
    tracker = ExcitationTracker(robot, partition, excitation, kp=settings.kp, kd=settings.kd)
    for k in range(0, run.t.size, 60):
        assert np.allclose(tracker(run.t[k], run.q[k], run.v[k]), run.tau_cmd[k, act], rtol=1e-12, atol=1e-9)
    # the accelerations of the recording (central differences) are the PLANT's under tau
    acc = (run.v[2:] - run.v[:-2]) * (RATE_HZ / 2.0)
    mid = slice(1, -1)

    def aba(robot_):
        states = zip(run.q[mid], run.v[mid], run.tau[mid], strict=True)
        return np.array([pin.aba(robot_.model, robot_.data, q, v, tau) for q, v, tau in states])

    scale = np.abs(acc).max()
    assert np.abs(aba(plant) - acc).max() < 0.02 * scale  # 0.4 % measured (O(dt^2))
    assert np.abs(aba(robot) - acc).max() > 1.0 * scale  # the nominal model: 48 times off


def test_the_active_joints_follow_the_reference_back_to_rest(case):
    robot, partition, _, _, settings, excitation, _, run = case
    angles = run.q[:, [robot.q_index(j) for j in partition.active]]
    reference, _, _ = excitation.series(run.t)
    excursion = np.abs(reference - excitation.start_rad).max(axis=0)  # 1.8-2.9 deg
    # joint 7's feedforward misses most of its plant inertia (0.05 of ~2 kg m^2): 0.37 deg lag
    assert np.all(np.abs(angles - reference).max(axis=0) < 0.25 * excursion)
    assert np.all(np.abs(run.v[:, partition.active_indices]) < 1.1 * settings.max_rate_rad_s)
    end_error = np.abs(angles[-1] - excitation.start_rad)
    assert np.all(end_error < np.radians(0.5)) and np.all(end_error[:-1] < np.radians(0.02))
    end_rate = np.abs(run.v[-1, partition.active_indices])  # 0.016 rad/s on joint 7, <= 0.002 else
    assert np.all(end_rate < 0.4 * settings.max_rate_rad_s) and np.all(end_rate[:-1] < 0.005)


def test_a_motion_outside_the_plants_joint_range_is_refused_before_it_runs(case):
    robot, partition, q0, plant, _, excitation, _, _ = case
    wild = Excitation(excitation.joints, excitation.start_rad, 10.0 * np.ones((6, 1)), 6.0)
    with pytest.raises(InvalidArgumentError, match="excitation of joint 2"):
        run_excitation(plant, partition, q0, wild, robot)


# --- telemetry ------------------------------------------------------------------------------


def test_noise_free_telemetry_is_the_run_in_the_base_frame_with_zero_momentum(case):
    _, _, _, plant, _, _, _, run = case
    t, q, v = momentum_samples(run, rate_hz=RATE_HZ)
    assert np.array_equal(t, run.t) and np.array_equal(v, run.v) and np.array_equal(q[:, 7:], run.q[:, 7:])
    assert np.all(q[:, :7] == IDENTITY_POSE)
    _, arm = largest_momentum(plant, run)
    assert max(np.linalg.norm(momentum(plant, qk, vk)) for qk, vk in zip(q, v, strict=True)) < 1e-10 * arm
    t2, q2, v2 = momentum_samples(run, rate_hz=RATE_HZ / 2)
    assert np.array_equal(t2, run.t[::2]) and np.array_equal(v2, run.v[::2])
    with pytest.raises(InvalidArgumentError) as err:
        momentum_samples(run, rate_hz=30.0)
    assert err.value.name == "rate_hz"


def test_telemetry_noise_has_the_asked_spread_and_follows_its_seed(case):
    run = case[-1]
    noise = {"angle_noise_rad": 1e-3, "rate_noise_rad_s": 2e-3, "linear_rate_noise_m_s": 5e-3}
    t, q, v = momentum_samples(run, rate_hz=RATE_HZ, seed=3, **noise)
    assert np.all(q[:, :7] == IDENTITY_POSE)
    for error, std in (
        (q[:, 7:] - run.q[:, 7:], 1e-3),  # 4207 draws: the spread to about 1 %
        (v[:, 3:] - run.v[:, 3:], 2e-3),  # base angular and joint rates, 6010 draws
        (v[:, :3] - run.v[:, :3], 5e-3),  # base linear velocity, 1803 draws: about 1.7 %
    ):
        assert error.std() == pytest.approx(std, rel=0.06)
        assert abs(error.mean()) < 4.0 * std / math.sqrt(error.size)
    _, q_same, v_same = momentum_samples(run, rate_hz=RATE_HZ, seed=3, **noise)
    assert np.array_equal(q_same, q) and np.array_equal(v_same, v)
    _, q_other, v_other = momentum_samples(run, rate_hz=RATE_HZ, seed=4, **noise)
    assert not np.any(q_other[:, 7:] == q[:, 7:]) and not np.any(v_other == v)
    _, _, v_default = momentum_samples(run, rate_hz=RATE_HZ, seed=3, rate_noise_rad_s=2e-3)
    assert (v_default[:, :3] - run.v[:, :3]).std() == pytest.approx(2e-3, rel=0.06)  # the rate's
    with pytest.raises(InvalidArgumentError) as err:
        momentum_samples(run, rate_hz=RATE_HZ, angle_noise_rad=-1e-3)
    assert err.value.name == "angle_noise_rad"


# --- the low-pass filter --------------------------------------------------------------------


def _series(signal_q, signal_v, n: int):
    t = np.arange(n) / RATE_HZ
    q = np.zeros((n, 14))
    q[:, :7] = [0.1, -0.2, 0.3, 0.0, 0.0, 0.0, 1.0]
    q[:, 7:] = signal_q(t[:, None] + np.arange(7) * 0.7)
    return t, q, signal_v(t[:, None] + np.arange(13) * 0.3)


def _butterworth_gain(f, fc):
    """|H|^2 of scipy's digital 4th-order Butterworth (bilinear, prewarped) at f [Hz]: the
    zero-phase forward-backward filter's gain."""
    return 1.0 / (1.0 + (np.tan(np.pi * f / RATE_HZ) / np.tan(np.pi * fc / RATE_HZ)) ** 8)


def test_a_low_frequency_motion_passes_and_the_cutoff_halves_it(case):
    fc = 2.0
    t, q, v = _series(lambda s: np.sin(2 * np.pi * 0.2 * s), lambda s: np.sin(2 * np.pi * fc * s), 2001)
    ts, qs, vs = smoothed(t, q, v, cutoff_hz=fc)
    kept = (t >= 2.0 / fc) & (t <= t[-1] - 2.0 / fc)  # trimmed 2 / fc = 1 s from each end
    assert np.array_equal(ts, t[kept]) and ts[0] == 1.0 and ts[-1] == 19.0
    assert np.array_equal(qs[:, :7], q[kept, :7])  # the base pose is not filtered
    middle = (ts >= 5.0) & (ts <= 15.0)
    gain_low = _butterworth_gain(0.2, fc)  # 1 - 1e-8
    assert np.abs(qs[middle, 7:] - gain_low * q[kept][middle, 7:]).max() < 1e-10  # no phase
    assert np.abs(vs[middle] - 0.5 * v[kept][middle]).max() < 1e-10  # |H(fc)|^2 = 1/2 exactly
    assert np.abs(qs[:, 7:] - q[kept, 7:]).max() < 1e-3  # near the trimmed ends: 4e-4 measured
    ts0, _, _ = smoothed(t, q, v, cutoff_hz=fc, trim_s=0.0)
    assert np.array_equal(ts0, t)


def test_white_noise_drops_by_the_filters_bandwidth():
    fc, rng = 2.0, np.random.default_rng(5)
    t, q, v = _series(lambda s: 0.0 * s, lambda s: 0.0 * s, 20000)
    q[:, 7:] = rng.normal(size=(t.size, 7))
    v = rng.normal(size=v.shape)
    _, qs, vs = smoothed(t, q, v, cutoff_hz=fc)
    # std ratio sqrt((2 / fs) int_0^{fs/2} |H|^4 df), about sqrt(0.9 * 2 fc / fs) = 0.19
    ratio = math.sqrt(
        2.0 / RATE_HZ * quad(lambda f: _butterworth_gain(f, fc) ** 2, 0, RATE_HZ / 2, points=[fc])[0]
    )
    assert ratio == pytest.approx(math.sqrt(2 * fc / RATE_HZ), rel=0.06)
    assert vs.std() == pytest.approx(ratio, rel=0.03) and qs[:, 7:].std() == pytest.approx(ratio, rel=0.03)


@pytest.mark.parametrize("cutoff", [50.0, 80.0, 0.0, -1.0, math.nan])
def test_a_cutoff_outside_zero_to_nyquist_is_refused(cutoff):
    t, q, v = _series(np.sin, np.cos, 200)
    with pytest.raises(InvalidArgumentError) as err:
        smoothed(t, q, v, cutoff_hz=cutoff)
    assert err.value.name == "cutoff_hz"


def test_a_trim_that_leaves_no_samples_is_refused():
    t, q, v = _series(np.sin, np.cos, 200)
    with pytest.raises(InvalidArgumentError) as err:
        smoothed(t, q, v, cutoff_hz=1.0)  # trims 2 s from each end of a 2 s series
    assert err.value.name == "trim_s"


# --- whitened rows and conditioning ---------------------------------------------------------


def test_whitened_momentum_noise_has_unit_covariance(case):
    robot, run = case[0], case[-1]
    _, q, v = momentum_samples(run, rate_hz=RATE_HZ)
    std = np.array([0.1] * 3 + [2.0] * 3 + [1.0] * 7)  # m/s, rad/s: unlike rows weigh unlike
    rng, p = np.random.default_rng(11), 10 * (robot.model.njoints - 1)
    for k in (0, 300, 600):
        h = rnea_mass_matrix(robot, q[k])[:6]  # the momentum rows, a route without CRBA
        blocks = 60  # 60 blocks of P draws each: 4800 draws of H dv
        dv = std[:, None] * rng.normal(size=(robot.nv, blocks * p))
        y = (h @ dv).reshape(6, blocks, p).transpose(1, 0, 2).reshape(6 * blocks, p)
        white = whitened(robot, np.repeat(q[k : k + 1], blocks, axis=0), y, std)
        draws = white.reshape(blocks, 6, p).transpose(1, 0, 2).reshape(6, -1)
        assert np.abs(np.cov(draws) - np.eye(6)).max() < 0.1  # 4800 draws: sampling error ~0.02
        # the whitening itself: lower triangular W with W S W^T = I, S = H diag(std^2) H^T
        w = whitened(robot, q[k : k + 1], np.eye(6, p), std)[:, :6]
        assert np.abs(w - np.tril(w)).max() <= 1e-12 * np.abs(w).max() and np.all(
            np.diag(w) > 0.0
        )  # LU rounding
        assert np.allclose(w @ (h * std**2) @ h.T @ w.T, np.eye(6), rtol=0, atol=1e-9)


def test_whitened_rows_are_each_samples_momentum_whitened(case):
    robot, run = case[0], case[-1]
    _, q, v = momentum_samples(run, rate_hz=RATE_HZ)
    q, v = q[::50], v[::50]
    y = stacked_regressor(robot, q, v)
    pi = parameter_vector(robot)
    white = whitened(robot, q, y)
    for k in range(len(q)):
        w = whitened(robot, q[k : k + 1], np.eye(6, y.shape[1]))[:, :6]
        assert np.allclose(
            white[6 * k : 6 * k + 6] @ pi, w @ (y[6 * k : 6 * k + 6] @ pi), rtol=1e-10, atol=1e-9
        )


def test_regressor_condition_compares_unit_columns(case):
    robot, run = case[0], case[-1]
    _, q, v = momentum_samples(run, rate_hz=RATE_HZ)
    cols = body_columns(robot, 7)
    assert regressor_condition(robot.model, q, v, cols[:1]) == pytest.approx(1.0, abs=1e-12)
    y = stacked_regressor(robot, q, v)[:, cols]
    s = np.linalg.svd(y / np.linalg.norm(y, axis=0), compute_uv=False)
    assert regressor_condition(robot.model, q, v, cols) == pytest.approx(s[0] / s[-1], rel=1e-9)
    assert regressor_condition(robot.model, q, np.zeros_like(v), cols) == math.inf  # at rest


def test_the_design_keeps_the_best_conditioned_draw(case):
    robot, partition, q0, _, settings, excitation, condition, _ = case
    columns = body_columns(robot, payload_body(robot))
    assert 1.0 <= condition < 1e3  # 27 measured on the payload body's ten columns
    more = ExcitationSettings(duration_s=6.0, candidates=3)
    first, _ = design_excitation(
        robot, partition, q0, columns, ExcitationSettings(duration_s=6.0, candidates=1)
    )
    assert np.array_equal(first.amplitudes_rad, excitation.amplitudes_rad)  # seeded
    _, best = design_excitation(robot, partition, q0, columns, more)
    assert best <= condition


# --- identification -------------------------------------------------------------------------


def test_noise_free_telemetry_gives_the_payload(case):
    robot, _, _, plant, _, _, _, run = case
    found = identify_run(robot, run, IdentificationSettings())
    truth = true_payload(robot, plant)
    p = found.payload
    assert found.samples == 601 and p.body == 7 and p.consistent and found.identifiability.rank == 10
    assert p.mass_kg == pytest.approx(20.0, rel=1e-6) and truth.mass == pytest.approx(20.0, rel=1e-12)
    assert np.linalg.norm(p.centroid_ee_m - truth.lever) < 1e-6
    assert np.linalg.norm(p.inertia_kg_m2 - truth.inertia) < 1e-6 * np.linalg.norm(truth.inertia)
    assert found.estimate.residual_norm < 1e-9


def test_noisy_telemetry_gives_the_payload_mass_within_five_percent(case):
    robot, _, _, plant, _, _, _, run = case
    settings = IdentificationSettings(angle_noise_rad=1e-4, rate_noise_rad_s=1e-4, seed=0, cutoff_hz=2.0)
    found = identify_run(robot, run, settings)
    # the cutoff trims 2 / fc from each end: 1 s at 2 Hz keeps 4 of the 6 s (the default 1 Hz
    # keeps 2 s and was 7 % biased over 20 seeds).  At 2 Hz, 20 seeds: mean 20.03 kg, spread
    # 0.26 kg (1.3 %), worst 2.6 %; 5 % is 3.8 spreads
    assert found.samples == 401
    assert found.payload.mass_kg == pytest.approx(20.0, rel=0.05)
    assert np.linalg.norm(found.payload.centroid_ee_m - true_payload(robot, plant).lever) < 0.05
    assert found.payload.mass_std_kg > 0.0


def _check_all(robot, plant, found, max_rank: int, states):
    ident, est = found.identifiability, found.estimate
    assert np.array_equal(ident.columns, np.arange(1, 80))  # every parameter but the base's mass
    assert ident.rank <= max_rank and len(ident.dependent) == 79 - ident.rank
    assert set(ident.dependent) <= set(parameter_names(robot)) and "base m" not in ident.dependent
    assert est.unknown.tolist() == list(range(1, 80))  # a step on every column but the scale
    nominal = parameter_vector(robot)
    assert est.estimate[0] == nominal[0]  # the base's mass: told (here the nominal's, the plant's)
    assert est.residual_norm < 1e-4 * est.prior_residual_norm  # the samples are fitted
    # what matters, M(q): the identified model's joint-space M^-1 is the plant's (the nominal's,
    # without the payload, is off by far more) at the samples' configurations
    model = with_parameters(robot, est.estimate, physical=False).model

    def joint_inverse(m, q):
        full = pin.crba(m, m.createData(), q)
        return np.linalg.inv(np.triu(full) + np.triu(full, 1).T)[6:, 6:]

    for q in states:
        truth = joint_inverse(plant.model, q)
        assert np.linalg.norm(joint_inverse(model, q) - truth) <= 0.05 * np.linalg.norm(truth)
        assert np.linalg.norm(joint_inverse(robot.model, q) - truth) >= 1.0 * np.linalg.norm(truth)


def test_every_identifiable_combination_is_the_plants(case):
    robot, _, _, plant, _, _, _, run = case
    found = identify_run(robot, run, IdentificationSettings(unknown="all"))
    assert found.payload is None and found.samples == 601
    _check_all(robot, plant, found, 58, run.q[::150])  # rank 57 on this short run


def test_generic_zero_momentum_samples_identify_58_of_79(case):
    robot, plant = case[0], case[3]
    rng = np.random.default_rng(2)
    q = np.tile(np.concatenate([IDENTITY_POSE, np.zeros(7)]), (150, 1))
    q[:, 7:] = rng.uniform(-np.pi, np.pi, (150, 7))
    v = rng.normal(size=(150, robot.nv))
    for qk, vk in zip(q, v, strict=True):  # the base twist of zero momentum, on the plant
        ag = pin.computeCentroidalMap(plant.model, plant.data, qk)
        vk[:6] = -np.linalg.solve(ag[:, :6], ag[:, 6:] @ vk[6:])
    t = np.arange(150) / RATE_HZ
    run = SimulationResult(t, q, v, np.zeros_like(v), 0, "zero-momentum samples")
    found = identify_run(robot, run, IdentificationSettings(unknown="all"))
    assert found.identifiability.rank == 58
    _check_all(robot, plant, found, 58, q[::30])


def test_a_run_at_rest_identifies_nothing_and_says_so(case):
    robot, q0 = case[0], case[2]
    t = np.arange(50) / RATE_HZ
    q, v = np.tile(q0, (50, 1)), np.zeros((50, robot.nv))
    with pytest.raises(InvalidArgumentError) as err:
        identify_run(robot, SimulationResult(t, q, v, v.copy(), 0, "at rest"))
    assert err.value.name == "unknown parameters" and "link 7 (joint7) m" in err.value.value


# --- settings -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("duration_s", 0.0),
        ("duration_s", math.inf),
        ("harmonics", 0),
        ("harmonics", 2.0),
        ("candidates", True),
        ("max_excursion_deg", -1.0),
        ("max_rate_rad_s", math.nan),
        ("seed", -1),
        ("kp", -1.0),
        ("kd", math.inf),
        ("inertia_floor_kg_m2", -0.1),
        ("rate_hz", 0.0),
    ],
)
def test_bad_excitation_settings_are_refused_by_name(field, value):
    with pytest.raises(InvalidArgumentError) as err:
        ExcitationSettings(**{field: value})
    assert err.value.name == field


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("unknown", "mass"),
        ("rate_hz", 0.0),
        ("angle_noise_rad", -1e-4),
        ("rate_noise_rad_s", math.nan),
        ("seed", -1),
        ("seed", 1.5),
        ("cutoff_hz", 0.0),
        ("base_mass_kg", -100.0),
    ],
)
def test_bad_identification_settings_are_refused_by_name(field, value):
    with pytest.raises(InvalidArgumentError) as err:
        IdentificationSettings(**{field: value})
    assert err.value.name == field
