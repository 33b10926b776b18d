"""One robust trial's simulation and its judged numbers (split from :mod:`fsjf.scenarios.studies.robust`).

:func:`closed_loop` is ``fsjf run``'s simulation with a disturbance and a divergence guard;
:func:`trial_metrics` judges a trial under the plant.  Angles [rad] (reports [deg]), torques [N m].
"""

from __future__ import annotations

import math

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.passive_pd import settling_time
from fsjf.scenarios.joint_inputs import passive_targets_si
from fsjf.scenarios.runner import SAMPLES_PER_S, SIM_TOL
from fsjf.scenarios.spec import Scenario
from fsjf.sim.simulate import SimulationResult, simulate_torque

#: A trial stops (not completed, so not met) once a joint turns faster than this [rad/s]:
#: one turn per second, ~100x what a met trial needs, reached only by a diverging loop, whose
#: 1e6-1e7 N m torques otherwise make the integration crawl (minutes per trial).
MAX_JOINT_RATE_RAD_S = 2.0 * math.pi


def joint_rate_guard(t: float, q, v) -> str | None:
    """The trials' state guard (:mod:`fsjf.sim.budget`): a reason once any joint rate
    ``|v[6:]|`` exceeds :data:`MAX_JOINT_RATE_RAD_S`, else ``None``."""
    rates = np.abs(np.asarray(v)[6:])
    k = int(np.argmax(rates))
    if rates[k] <= MAX_JOINT_RATE_RAD_S:
        return None
    return (
        f"joint {k + 1} turns at {rates[k]:.3g} rad/s, more than {MAX_JOINT_RATE_RAD_S:.3g} rad/s: "
        "the loop diverged"
    )


def closed_loop(
    plant, partition, q0, scenario: Scenario, controller, disturbance=None, *, v0=None
) -> SimulationResult:
    """``controller`` closed loop on ``plant`` for the scenario's duration from ``(q0, v0)``
    (default at rest): the simulation of ``fsjf run`` (same samples, tolerances and arguments),
    with the ``disturbance`` added and :func:`joint_rate_guard` (which changes nothing until it
    stops a diverging trial)."""
    duration = scenario.duration_s
    t_eval = np.linspace(0.0, duration, int(round(duration * SAMPLES_PER_S)) + 1)
    kwargs = {} if disturbance is None else {"disturbance": disturbance}
    return simulate_torque(
        plant,
        partition,
        q0,
        np.zeros(plant.nv) if v0 is None else v0,
        (0.0, duration),
        controller,
        t_eval=t_eval,
        scenario=scenario.name,
        rtol=SIM_TOL,
        atol=SIM_TOL,
        stop=joint_rate_guard,
        **kwargs,
    )


def trial_metrics(physics: SimulationResult, robot, partition: Partition, scenario: Scenario) -> dict:
    """The judged numbers of one trial (module docstring), JSON-ready."""
    duration = scenario.duration_s
    completed = physics.success and abs(float(physics.t[-1]) - duration) <= 1e-9 * max(1.0, duration)
    tau = physics.tau[:, partition.active_indices]
    span = max(float(physics.t[-1] - physics.t[0]), 1e-300)
    out = {
        "completed": bool(completed),
        "task_met": None,
        "final_error_deg": None,
        "settling_time_s": None,
        "peak_torque_Nm": float(np.abs(tau).max()),
        "chattering_Nm_per_s": float(np.abs(np.diff(tau, axis=0)).sum() / span),
        "nfev": int(physics.metadata["nfev"]),
    }
    if scenario.kind != "pd":  # a task scenario: judged by its targets (robust_task)
        return out
    targets = passive_targets_si(robot, scenario)
    error = targets - physics.q[:, [robot.q_index(j) for j in partition.passive]]
    band = math.radians(scenario.pd["settle_band_deg"])
    final = np.degrees(np.abs(error[-1]))
    settle = [settling_time(physics.t, error[:, k], band) for k in range(error.shape[1])]
    out["task_met"] = bool(completed and np.all(final <= scenario.pd["settle_band_deg"]))
    out["final_error_deg"] = float(final.max())
    out["settling_time_s"] = None if None in settle or not completed else float(max(settle))
    return out


__all__ = ["MAX_JOINT_RATE_RAD_S", "closed_loop", "joint_rate_guard", "trial_metrics"]
