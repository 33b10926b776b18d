"""The task controllers of a robustness study (:mod:`fsjf.scenarios.studies.robust`) on a
``kind = "plan"`` scenario: ``task-pd`` and ``task-smc`` on the scenario's rows.

- ``task-pd``: :class:`~fsjf.motion.task_pd.TaskPD` built exactly as ``fsjf run NAME
  --planner task-pd`` builds it (rows, reference, ``[task_pd]`` settings), so on a plant
  identical to the nominal model a trial is that run, bit for bit;
- ``task-smc``: :class:`~fsjf.motion.task_sliding_mode.TaskSlidingMode` on the same rows,
  reference and null-space settings, with the gains of :func:`task_smc_design`.

A trial is judged like ``fsjf run`` judges it, under the plant's physics: every
``[targets]`` entry (:func:`fsjf.scenarios.targets.judge_task`) and the joint limits
(:func:`fsjf.scenarios.limit_targets.judge_limits`), and the run completed.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import TorqueMaps
from fsjf.motion.task_pd import TaskPD
from fsjf.motion.task_sliding_mode import TaskSlidingMode
from fsjf.robot.perturbation import perturb_robot
from fsjf.scenarios.limit_targets import judge_limits
from fsjf.scenarios.planners.task_pd_task import scenario_task_reference, settings_of
from fsjf.scenarios.planners.task_reference import sample_trajectory
from fsjf.scenarios.targets import judge_task, scenario_targets

TASK_CONTROLLERS = ("task-pd", "task-smc")
#: The [targets] key whose tolerance sets each block's boundary layer, and its unit to SI.
_BLOCK_TOLERANCE = {
    "ee_linear": ("ee_final_position_m", 1.0),
    "passive": ("passive_final_deg", math.pi / 180),
}


def _task_rows(maps, rows, partition: Partition, n_passive: int):
    """(M_task (f, a), per-row block names) of ``rows`` from the maps."""
    pick = {"ee_linear": maps.M_etau[:3], "ee_angular": maps.M_etau[3:], "passive": maps.M_ptau}
    pick["base_angular"] = maps.M_btau[3:]
    m = np.vstack([pick[b] for b in rows])
    names = [b for b in rows for _ in range(n_passive if b == "passive" else 3)]
    return m, names


def disturbance_reach(robot, disturbance, q0) -> tuple[np.ndarray, np.ndarray]:
    """``(bounds (nv,), M^-1 (nv, nv))`` at q0 on the nominal model: the bound of each
    generalized force the disturbance can apply (base force [N] and moment [N m] times
    sqrt(3) for the change of axes, joint torques [N m]), and the inverse mass matrix, so
    that ``|R M^-1| bounds`` bounds the accelerations of rows R it causes (from rest)."""
    d = disturbance
    bounds = np.concatenate(
        [np.full(3, math.sqrt(3) * d.base_force_N), np.full(3, math.sqrt(3) * d.base_torque_Nm)]
        + [np.full(robot.nv - 6, d.joint_torque_Nm)]
    )
    m = pin.crba(robot.model, robot.data, q0)
    m = np.triu(m) + np.triu(m, 1).T
    return bounds, np.linalg.inv(m)


def task_smc_design(study, robot, partition, q0, rng, samples: int, bandwidth: float) -> dict:
    """The gains of ``task-smc`` (the design rule of :mod:`fsjf.motion.task_sliding_mode`), at (q0, v = 0):

    - ``lam = k = kd/2`` per block (``[task_pd]`` kd, default 2 /s), ``phi = lam tol / 2``
      with tol the block's ``[targets]`` tolerance (ee final position [m], passive final [rad]);
    - eps: the largest row sum of ``|G - E|`` over ``samples`` plants drawn with ``rng``,
      G = the plant's task accelerations per commanded one (``M_task^plant M_tauA A^+``),
      times 1.1, capped at 0.95;
    - ``switching_gain = 2 D`` per block, D the largest task acceleration the disturbance
      bounds can cause (``|J M^-1| b`` on the nominal model, ``/(1 - mass)``), >= 1e-6;
    - ``phi`` widened to ``K / (1 - eps) / bandwidth`` when larger (as for ``smc``).

    Estimated at the initial state, not proven along the run.
    """
    settings = settings_of(study.scenario)
    rows, _, _ = scenario_task_reference(robot, partition, study.scenario, q0)
    p = len(partition.passive)
    v0 = np.zeros(robot.nv)
    nominal = TorqueMaps(robot, partition)(q0, v0)
    m_nom, names = _task_rows(nominal, rows, partition, p)
    a_nom = m_nom @ nominal.M_tauA
    solve = nominal.M_tauA @ np.linalg.pinv(a_nom)  # commanded task acceleration -> torque
    eps = 0.0
    if not study.uncertainty.is_zero:
        for _ in range(samples):
            plant = perturb_robot(robot, study.uncertainty, rng)
            m_plant, _ = _task_rows(TorqueMaps(plant, partition)(q0, v0), rows, partition, p)
            eps = max(eps, float(np.abs(m_plant @ solve - np.eye(len(names))).sum(axis=1).max()))
    eps = min(0.95, 1.1 * eps)
    bounds, inv = disturbance_reach(robot, study.disturbance, q0)
    jac = pin.computeFrameJacobian(robot.model, robot.data, q0, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
    rows_of = {
        "ee_linear": jac[:3] @ inv,
        "ee_angular": jac[3:] @ inv,
        "passive": inv[partition.passive_indices],
    }
    rows_of["base_angular"] = inv[3:6]
    kd = settings["kd"] if not isinstance(settings["kd"], dict) else 2.0
    lam = 0.5 * float(kd)
    design = {"lam": {}, "k": {}, "switching_gain": {}, "boundary_layer": {}, "disturbance_accel": {}}
    for b in rows:
        key, unit = _BLOCK_TOLERANCE.get(b, ("ee_final_orientation_deg", math.pi / 180))
        tol = study.scenario.targets.get(key, 0.1) * unit
        accel = float(np.max(np.abs(rows_of[b]) @ bounds)) / (1.0 - study.uncertainty.mass)
        switching = max(2.0 * accel, 1e-6)
        design["lam"][b], design["k"][b] = lam, lam
        design["switching_gain"][b], design["disturbance_accel"][b] = switching, accel
        design["boundary_layer"][b] = max(0.5 * lam * tol, switching / (1.0 - eps) / bandwidth)
    return {**design, "gain_error": eps, "bandwidth_per_s": bandwidth}


def build_task_controller(kind: str, robot, partition: Partition, scenario, q0, design: dict | None):
    """``task-pd`` (as ``fsjf run --planner task-pd``) or ``task-smc`` on the nominal robot."""
    rows, reference, _ = scenario_task_reference(robot, partition, scenario, q0)
    settings = settings_of(scenario)
    if kind == "task-pd":
        return TaskPD(robot, partition, rows, reference, **settings)
    gains = {k: design[k] for k in ("lam", "k", "switching_gain", "boundary_layer", "gain_error")}
    return TaskSlidingMode(robot, partition, rows, reference, **settings, **gains)


def task_trial_metrics(physics, plant, partition: Partition, scenario, q0, completed: bool) -> dict:
    """``task_met`` and the errors of one task trial, judged under the plant's physics."""
    _, _, trajectory = scenario_task_reference(plant, partition, scenario, q0)
    ee_desired, ee_rotation = sample_trajectory(trajectory, physics.t)
    entries = judge_task(physics, plant, partition, scenario_targets(scenario), ee_desired, ee_rotation)
    entries += judge_limits(plant, partition, physics, scenario)[1]
    by_name = {e["name"]: e for e in entries}
    passive = [e["error"] for n, e in by_name.items() if n.startswith("passive_final")]
    worst = max(
        entries, key=lambda e: math.inf if e["error"] is None else e["error"] / max(e["tolerance"], 1e-300)
    )
    return {
        "task_met": bool(completed and all(e["met"] for e in entries)),
        "final_error_deg": float(max(passive)) if passive else None,
        "ee_final_error_m": by_name.get("ee_final_position", {}).get("error"),
        "ee_path_deviation_m": by_name.get("ee_path_deviation", {}).get("error"),
        "missed": [e["name"] for e in entries if not e["met"]],
        "worst_target": worst["name"],
    }


__all__ = [
    "TASK_CONTROLLERS",
    "build_task_controller",
    "disturbance_reach",
    "task_smc_design",
    "task_trial_metrics",
]
