"""Sliding-mode control of the passive joints: the commanded sliding dynamics on the nominal
model, finite-time reaching of the boundary layer on a perturbed plant."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG, random_state

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.passive_pd import constant_reference
from fsjf.motion.sliding_mode import PassiveSlidingMode, smc_from_pd_gains
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.simulate import simulate_torque


def _passive_acceleration(robot, part, q, v, tau_a):
    tau = np.zeros(robot.nv)
    tau[part.active_indices] = tau_a
    return pin.aba(robot.model, robot.data, q, v, tau)[part.passive_indices]


@pytest.mark.parametrize("passive", [[1], [2, 5]])
def test_nominal_sliding_dynamics(ssrms_light, rng, passive):
    """On the model it was designed on: s' = -k s - K sat(s/phi), through pin.aba."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive)
    smc = PassiveSlidingMode(
        robot,
        part,
        constant_reference(np.full(len(passive), -0.5)),
        lam=0.3,
        k=0.2,
        switching_gain=0.01,
        boundary_layer=0.05,
        gain_error=0.25,
    )
    for _ in range(5):
        q, v = random_state(robot, rng, velocity_scale=0.2)
        e, edot, acc_d = smc.errors(0.0, q, v)
        s = edot + smc.lam * e
        thetaddot = _passive_acceleration(robot, part, q, v, smc(0.0, q, v))
        sdot = acc_d - thetaddot + smc.lam * edot
        u_n = acc_d + smc.lam * edot + smc.k * s
        gain = (0.25 * np.abs(u_n).max() + 0.01) / 0.75  # the design rule, by hand
        np.testing.assert_allclose(sdot, -smc.k * s - gain * np.clip(s / 0.05, -1, 1), rtol=1e-7, atol=1e-10)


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
