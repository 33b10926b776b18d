"""The law of a PD scenario (``kind = "pd"``): eq 82 through eq 56 or 49, and eq 78's zeta.

- ``--planner exact`` / ``paper``: the paper's law as printed, eq 82 with eq 56 (exact) or
  eq 49 (paper) for M_PA, C_PA and no null-space term, unless the scenario's
  ``[pd] null_space_damping`` c > 0 asks for ``zeta = -c thetadot_A``.
- ``--planner auto``: eq 82 with eq 56 and eq 78's joint-range term
  (:class:`fsjf.motion.limit_avoidance.JointRangeNullSpace`,
  ``zeta = -k_H dH/dtheta_A - c thetadot_A``; c is the scenario's ``null_space_damping`` where
  it gives one > 0, else :data:`~fsjf.motion.limit_avoidance.LIMIT_DAMPING`).  On
  pd-regulate the paper's law winds joint 2 to -361 deg (limit use 2.006); with the term
  every joint stays inside [-180, 180] deg and joint 1 follows the same closed form.

``summary["pd"]["null_space"]`` says which term ran (``None``: the paper's law).
"""

from __future__ import annotations

from collections.abc import Callable

from fsjf.coupling.partition import Partition
from fsjf.motion.limit_avoidance import LIMIT_DAMPING, JointRangeNullSpace
from fsjf.robot.model import Robot
from fsjf.scenarios.pd_summary import pd_summary
from fsjf.scenarios.planners.task_reference import constant_reference
from fsjf.scenarios.spec import Scenario

#: ``choose_planner``'s reason for a PD scenario under ``auto`` (the gains follow in ``method``).
AUTO_PD_REASON = (
    "a PD scenario: auto runs the PD law of eq 82 (eq 56, exact) with eq 78's joint-range "
    "null-space term (Chan-Dubey, fsjf.motion.limit_avoidance), which keeps the active joints "
    "inside their ranges without changing the passive joints' error dynamics; --planner exact "
    "runs the paper's law without it"
)


def auto_null_space(robot: Robot, partition: Partition, scenario: Scenario) -> JointRangeNullSpace:
    """The joint-range term ``auto`` adds: the default push, and the scenario's damping where
    it asks for one (> 0), else :data:`~fsjf.motion.limit_avoidance.LIMIT_DAMPING`."""
    damping = scenario.pd.get("null_space_damping", 0.0) or LIMIT_DAMPING
    return JointRangeNullSpace(robot, partition, damping=damping)


def run_pd_task(
    robot: Robot,
    partition: Partition,
    scenario: Scenario,
    q0,
    targets_si,
    form: str,
    auto: bool,
    run_pd: Callable,
) -> tuple[object, Callable, str, dict]:
    """``(physics, reference, method, summary["pd"])`` of the PD scenario under eq 82 in ``form``
    (``"exact"`` or ``"paper"``), with :func:`auto_null_space` when ``auto``.

    ``q0`` (nq,) and ``targets_si`` (p,) [rad | m] are the start and the passive targets;
    ``run_pd(robot, partition, q0, duration, reference, kp, kd, form, name, damping,
    zeta=...)`` runs the closed loop (the runner's, with its clock and tolerances); ``reference``
    is ``t -> (theta_d (p,), 0, 0)``, the set-point of eq 82."""
    kp, kd = scenario.pd["kp"], scenario.pd["kd"]
    damping = scenario.pd.get("null_space_damping", 0.0)
    term = auto_null_space(robot, partition, scenario) if auto else None
    reference = constant_reference(targets_si)
    physics = run_pd(
        robot, partition, q0, scenario.duration_s, reference, kp, kd, form,
        scenario.name, 0.0 if auto else damping, zeta=term,
    )  # fmt: skip
    method = f"second-order PD (eq 82) with {'eq 56 (exact)' if form == 'exact' else 'eq 49 (paper)'}"
    if term is not None:
        method += f" and {term.describe()}"
        null_space = term.to_dict()
    elif damping:
        method += f" and eq 78's null-space term zeta = -{damping} thetadot_A"
        null_space = {"law": "zeta = -c thetadot_A", "damping_per_s": damping}
    else:
        null_space = None
    table = pd_summary(robot, partition, physics, q0, targets_si, scenario.pd)
    return physics, reference, method, {**table, "null_space": null_space}


__all__ = ["AUTO_PD_REASON", "auto_null_space", "run_pd_task"]
