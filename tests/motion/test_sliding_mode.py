"""Sliding-mode control of the passive joints: the commanded sliding dynamics on the nominal
model, finite-time reaching of the boundary layer on a perturbed plant, the layer and lambda
for a band, and the self-motion bound of the null-space damping."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG, random_state
from scipy.integrate import solve_ivp

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.passive_pd import constant_reference
from fsjf.motion.sliding_mode import (
    PassiveSlidingMode,
    layer_for_band,
    self_motion_damping,
    settling_bound,
    sliding_acceleration,
    smc_from_pd_gains,
)
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot
from fsjf.robot.state import make_configuration
from fsjf.scenarios.studies.robust_task import disturbance_reach
from fsjf.sim.disturbance import DisturbanceBounds, draw_disturbance
from fsjf.sim.simulate import simulate_torque


def _passive_acceleration(robot, part, q, v, tau_a):
    tau = np.zeros(robot.nv)
    tau[part.active_indices] = tau_a
    return pin.aba(robot.model, robot.data, q, v, tau)[part.passive_indices]


#: (lam, k, switching_gain, boundary_layer, gain_error): a generic set, and the light base's
#: design for a 0.5 N m disturbance (lambda raised to 1.85 /s for phi/lambda = band/2).
GAINS = [(0.3, 0.2, 0.01, 0.05, 0.25), (1.8526, 0.033736, 0.04042, 0.0016167, 0.0)]


@pytest.mark.parametrize("gains", GAINS)
@pytest.mark.parametrize("passive", [[1], [2, 5]])
def test_nominal_sliding_dynamics(ssrms_light, rng, passive, gains):
    """On the model it was designed on: s' = -k s - K sat(s/phi), through pin.aba."""
    lam, k, switching, phi, eps = gains
    robot = ssrms_light
    part = Partition.for_robot(robot, passive)
    smc = PassiveSlidingMode(
        robot,
        part,
        constant_reference(np.full(len(passive), -0.5)),
        lam=lam,
        k=k,
        switching_gain=switching,
        boundary_layer=phi,
        gain_error=eps,
    )
    for scale in (0.2, 0.2, 0.2, 1e-3, 1e-4):  # the last ones have states inside the layer
        q, v = random_state(robot, rng, velocity_scale=scale)
        q[[robot.q_index(j) for j in passive]] = -0.5 + rng.uniform(-1, 1, len(passive)) * scale
        e, edot, acc_d = smc.errors(0.0, q, v)
        s = edot + smc.lam * e
        thetaddot = _passive_acceleration(robot, part, q, v, smc(0.0, q, v))
        sdot = acc_d - thetaddot + smc.lam * edot
        u_n = acc_d + smc.lam * edot + smc.k * s
        gain = (eps * np.abs(u_n).max() + switching) / (1 - eps)  # the design rule, by hand
        np.testing.assert_allclose(sdot, -k * s - gain * np.clip(s / phi, -1, 1), rtol=1e-7, atol=1e-10)


def test_boundary_layer_reached_in_finite_time_on_a_perturbed_plant(ssrms):
    """Table 2 base, 20 % mass uncertainty and a 20 kg payload: with k = 0 only the switching
    term drives s, and |s| <= phi is reached before (|s0| - phi) / eta with eta = K/2 (the
    model error takes at most half of K here), and kept."""
    nominal = ssrms
    part = Partition.for_robot(nominal, [1])
    plant = perturb_robot(nominal, PlantUncertainty.relative(0.2, payload_kg=20.0), np.random.default_rng(11))
    q0 = make_configuration(nominal, np.radians(PAPER_Q_DEG))
    target = np.radians([-30.0])
    lam, gain, phi = 0.25, 0.03, 2e-3
    smc = PassiveSlidingMode(
        nominal,
        part,
        constant_reference(target),
        lam=lam,
        k=0.0,
        switching_gain=gain,
        boundary_layer=phi,
        gain_error=0.3,
    )
    t = np.linspace(0.0, 6.0, 601)
    res = simulate_torque(
        plant, part, q0, np.zeros(nominal.nv), (0.0, 6.0), smc, t_eval=t, rtol=1e-10, atol=1e-10
    )
    assert res.success
    s = np.array([smc.sliding_variable(tk, q, v)[0] for tk, q, v in zip(res.t, res.q, res.v, strict=True)])
    bound = (abs(s[0]) - phi) / (0.5 * gain)
    inside = np.flatnonzero(np.abs(s) <= phi)
    assert inside.size and res.t[inside[0]] <= bound
    assert np.abs(s[inside[0] :]).max() <= phi * (1 + 1e-6)
    assert abs(s[0]) > 10 * phi  # it had a long way to go


@pytest.mark.parametrize(
    ("switching", "eps"), [(1e-4, 0.0), (1e-4, 0.95), (0.0404, 0.0), (0.0116, 0.29), (0.025, 0.5)]
)
def test_layer_for_band_keeps_phi_over_lambda_within_half_the_band(switching, eps):
    """phi/lambda <= band/2 with the switching slope (D + eta)/((1 - eps) phi) <= bandwidth,
    lambda raised only when needed, and when raised, to the least value doing both, with
    k lambda kept."""
    band, bandwidth, lam0 = np.radians(0.1), 25.0, 0.25
    got = layer_for_band(lam0, lam0, switching, eps, band, bandwidth, lam_max=2.5)
    lam, phi = got["lam"], got["boundary_layer"]
    assert got["band_covered"]
    assert phi / lam <= 0.5 * band * (1 + 1e-12)
    assert switching / ((1 - eps) * phi) <= bandwidth * (1 + 1e-12)
    assert lam >= lam0 and got["k"] * lam == pytest.approx(lam0 * lam0, rel=1e-12)
    if lam > lam0:  # raised: both conditions bind, a smaller lambda would break one
        assert phi / lam == pytest.approx(0.5 * band, rel=1e-12)
        assert switching / ((1 - eps) * phi) == pytest.approx(bandwidth, rel=1e-12)
    else:
        assert phi == pytest.approx(max(0.5 * lam0 * band, switching / (1 - eps) / bandwidth))


def test_layer_for_band_says_when_lambda_max_binds():
    """Out of reach (lambda would have to be 22.9 /s): the scenario's gains stay, phi is the
    bandwidth's, and the band is not claimed."""
    band = np.radians(0.1)
    got = layer_for_band(0.25, 0.25, 0.5, 0.0, band, 25.0, lam_max=5.0)
    assert (got["lam"], got["k"]) == (0.25, 0.25) and not got["band_covered"]
    assert got["boundary_layer"] == pytest.approx(0.5 / 25.0)
    assert got["boundary_layer"] / got["lam"] > 0.5 * band  # the honest, wider bound
    assert layer_for_band(0.25, 0.25, 0.5, 0.0, band, 25.0, lam_max=30.0)["band_covered"]


@pytest.mark.parametrize(
    ("lam", "k", "disturbance", "eps", "delta"),
    [
        (0.25, 0.25, 0.0, 0.0, 0.0),  # pd-regulate's default design (eta = 1e-4)
        (1.8526, 0.033736, 0.0202, 0.0, 0.0),  # the light base's, 0.5 N m
        (0.7408, 0.08437, 0.00577, 0.2856, -0.2856),  # Table 2, U = 0.2, 20 kg, 0.5 N m
        (0.5, 0.0, 0.01, 0.0, 0.0),  # k = 0
    ],
)
def test_settling_bound_holds_against_the_worst_disturbance(lam, k, disturbance, eps, delta):
    """The scalar passive loop from rest at 20 deg, on a plant with gain 1 + delta (|delta| <=
    eps) and the disturbance d = -D sign(s) (the slowest reaching): |e| <= band from the
    bound on, and the bound is not loose by more than 2.5x."""
    band, e0 = np.radians(0.1), np.radians(20.0)
    switching = max(2 * disturbance, 1e-4)
    phi = max(0.5 * lam * band, switching / (1 - eps) / 25.0)
    bound = settling_bound(e0, 0.0, lam, k, switching - disturbance, phi, band)

    def rhs(t, y):
        e, edot = y
        s = edot + lam * e
        acc = sliding_acceleration(0.0, e, edot, lam, k, switching, phi, eps)
        return [edot, -((1 + delta) * acc - disturbance * np.sign(s))]  # e'' = -thetaddot_P

    t = np.linspace(0.0, 2.0 * bound, 4001)
    sol = solve_ivp(rhs, (0.0, t[-1]), [e0, 0.0], t_eval=t, rtol=1e-9, atol=1e-12, max_step=0.05)
    outside = np.flatnonzero(np.abs(sol.y[0]) > band)
    settled = t[outside[-1] + 1]
    assert settled <= bound < 2.5 * settled
    assert settling_bound(e0, 0.0, lam, k, 1e-4, 1.01 * lam * band, band) == np.inf  # phi/lambda > band


def test_self_motion_damping_rule():
    assert self_motion_damping(9.4, 0.5, 0.5, 25.0) == pytest.approx((18.8, 0.5))
    assert self_motion_damping(0.0, 0.5, 0.5, 25.0) == (0.5, 0.0)  # the floor
    d, rate = self_motion_damping(100.0, 0.5, 0.5, 25.0)  # the bandwidth caps d; the bound says so
    assert d == 25.0 and rate == pytest.approx(4.0)
    with pytest.raises(InvalidArgumentError):
        self_motion_damping(1.0, 0.0, 0.5, 25.0)


def test_null_space_damping_bounds_the_wrist_self_motion(ssrms_light):
    """Light base, nominal model, 0.5 N m on every joint and the base: joint 7, which the
    passive row of joint 1 does not see, turns at most A_7/d with zeta = -d thetadot_A, A_7 the
    largest acceleration the disturbance can cause on it; with d = 0.5 /s it turns faster."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    bounds = DisturbanceBounds(0.5, 0.5, 0.5)
    reach, inverse_mass = disturbance_reach(robot, bounds, q0)
    wrist = robot.nv - 1
    accel = float(np.abs(inverse_mass[wrist]) @ reach)
    assert accel > 9.0  # 0.053 kg m^2 about its axis
    disturbance = draw_disturbance(robot, bounds, np.random.default_rng(1))
    t = np.linspace(0.0, 8.0, 241)
    fastest, active = {}, part.active_indices
    for d in (self_motion_damping(accel, 0.5, 0.5, 25.0)[0], 0.5):
        smc = PassiveSlidingMode(
            robot,
            part,
            constant_reference(np.radians([-30.0])),
            lam=1.85,
            k=0.0338,
            switching_gain=0.0404,
            boundary_layer=0.0016,
            null_space=lambda t, q, v, d=d: -d * v[active],
        )
        res = simulate_torque(
            robot, part, q0, np.zeros(robot.nv), (0.0, 8.0), smc, t_eval=t, disturbance=disturbance
        )
        assert res.success
        # A_7 along the run (M^-1 varies a little with q), then the bound
        along = max(float(np.abs(disturbance_reach(robot, bounds, q)[1][wrist]) @ reach) for q in res.q[::30])
        fastest[d] = (float(np.abs(res.v[:, wrist]).max()), along / d)
    (rate, bound), (slow_rate, slow_bound) = fastest.values()
    assert rate <= bound * 1.01 and rate > 0.2 * bound  # within the bound, and not trivially
    assert slow_rate > 1.0 and slow_rate > 2 * rate  # what the damping prevented


def test_default_gains_from_pd():
    g = smc_from_pd_gains(0.5, np.radians(0.1))
    assert g["lam"] == g["k"] == 0.25
    # |e| <= phi / lam = band / 2 once in the layer
    assert g["boundary_layer"] / g["lam"] == pytest.approx(np.radians(0.1) / 2)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"lam": 0.0},
        {"k": -1.0},
        {"switching_gain": float("inf")},
        {"boundary_layer": 0.0},
        {"gain_error": 1.0},
        {"form": "other"},
    ],
)
def test_bad_gains(ssrms, kwargs):
    part = Partition.for_robot(ssrms, [1])
    base = {"lam": 0.25, "k": 0.25, "switching_gain": 0.01, "boundary_layer": 1e-3}
    with pytest.raises(InvalidArgumentError):
        PassiveSlidingMode(ssrms, part, constant_reference([0.0]), **{**base, **kwargs})
