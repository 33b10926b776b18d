"""CSQP benchmark (issue 23): the two-stage solve (soft FDDP, then CSQP) on track-ee-and-regulate.

``python scripts/bench_csqp.py [--repeats N] [--knots 50,100] [--scenario NAME] [--passive J]``

For each knot count: the scenario's OCP task (as ``--planner ocp`` builds it, read only),
with the hard constraints the planner puts on it
(:func:`fsjf.scenarios.planners.ocp_hard.scenario_hard_constraints`: every joint in [-180,
180] deg with a 0.1 deg margin, rates within the smallest of the scenario's bound and the
robot's finite velocity limits (else 0.5 rad/s), the ee inside 0.55 x the path tolerance per
axis around the reference at each knot, at the end the passive joints within half their
tolerance and every joint rate within 1e-3 rad/s, and the base attitude band where the task
holds it) and the task's rate and torque bounds set as
:func:`~fsjf.scenarios.planners.ocp_hard.plan_hard` sets them, solved ``--repeats`` times on
one core (BLAS pinned to one thread). It prints the median wall time of each stage with its
iterations, the CSQP measures (KKT, constraint and gap norms, QP iterations), then runs the
last plan under fsjf's physics (``execute_ocp``: pin.aba + DOP853 at 1e-12, torques held per
knot with the solver's gains) and prints, at the scenario's 30 samples per second: the final
ee error, the largest Euclidean distance from the reference at the same time, the passive
joints' final angles, the largest |joint angle|, the peak torque, the largest |tau_b|,
|tau_P| applied and the momentum drift."""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import statistics  # noqa: E402

import numpy as np  # noqa: E402

from fsjf.coupling.partition import Partition  # noqa: E402
from fsjf.motion.ocp_two_stage import plan_two_stage  # noqa: E402
from fsjf.scenarios.planners.ocp_hard import effort_bound, scenario_hard_constraints  # noqa: E402
from fsjf.scenarios.planners.ocp_task import ocp_task_from_scenario  # noqa: E402
from fsjf.scenarios.runner import SAMPLES_PER_S, initial_configuration, scenario_robot  # noqa: E402
from fsjf.scenarios.spec import load_scenario  # noqa: E402
from fsjf.sim.monitors import relative_momentum_drift  # noqa: E402
from fsjf.sim.ocp_execution import execute_ocp  # noqa: E402
from fsjf.sim.replay import ee_positions  # noqa: E402


def physics(robot, partition, scenario, task, plan) -> dict:
    """The plan executed with feedback on fsjf's physics, measured at the scenario's samples."""
    t_eval = np.linspace(0.0, task.duration_s, int(round(task.duration_s * SAMPLES_PER_S)) + 1)
    res = execute_ocp(robot, partition, plan, feedback=True, t_eval=t_eval)
    joints = np.degrees(res.q[:, [robot.q_index(j) for j in robot.joint_numbers]])
    out = {
        "completed": bool(res.success),
        "passive_final_deg": {j: float(np.degrees(res.q[-1, robot.q_index(j)])) for j in partition.passive},
        "max_abs_joint_deg": float(np.abs(joints).max()),
        "worst_joint": int(robot.joint_numbers[int(np.abs(joints).max(0).argmax())]),
        "peak_tau_Nm": float(np.abs(res.tau).max()),
        "tau_b_P_max": float(
            np.abs(np.hstack([res.tau[:, :6], res.tau[:, partition.passive_indices]])).max()
        ),
    }
    drift, scale = relative_momentum_drift(robot, res.q, res.v)
    out["momentum_drift_rel"], out["momentum_drift_abs"] = drift, drift * scale
    if task.ee_target_m is not None:
        ee = ee_positions(robot, res.q)
        out["ee_final_m"] = float(np.linalg.norm(ee[-1] - task.ee_target_m))
        if task.ee_path is not None:
            ref = np.array([task.ee_path(float(t)) for t in res.t])
            out["path_max_m"] = float(np.linalg.norm(ee - ref, axis=1).max())
    return out


def bench(scenario, knots: int, repeats: int) -> None:
    robot = scenario_robot(scenario)
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    task = ocp_task_from_scenario(robot, scenario, q0, {"knots": knots})
    hard = scenario_hard_constraints(robot, scenario, task)
    task = dataclasses.replace(  # as plan_hard sets them
        task,
        velocity_bound_rad_s=hard.velocity_bound_rad_s,
        tau_max_Nm=effort_bound(robot, partition, scenario, task),
    )
    runs = [plan_two_stage(robot, partition, q0, np.zeros(robot.nv), task, hard) for _ in range(repeats)]
    soft, csqp = runs[-1].soft.status, runs[-1].plan.status
    soft_s = statistics.median(r.soft.status.wall_s for r in runs)
    csqp_s = statistics.median(r.plan.status.wall_s for r in runs)
    both_s = statistics.median(r.wall_s for r in runs)
    print(
        f"{scenario.name}, joints {list(partition.passive)} passive, {knots} RK4 knots, medians of {repeats}:"
    )
    print(
        f"  soft FDDP (w_v >= 1e3): {soft_s:.2f} s, {soft.iterations} iterations, converged {soft.converged}"
    )
    print(
        f"  CSQP: {csqp_s:.2f} s, {csqp.iterations} iterations, converged {csqp.converged}, KKT {csqp.kkt:.2e}, "
        f"constraint norm {csqp.constraint_norm:.2e}, gap norm {csqp.gap_norm:.2e}, {csqp.qp_iterations} QP iterations"
    )
    print(f"  both stages: {both_s:.2f} s; plan violations {csqp.violations}")
    for name, run in (("soft plan", runs[-1].soft), ("CSQP plan", runs[-1].plan)):
        p = physics(robot, partition, scenario, task, run)
        passive = ", ".join(f"joint {j} {a:.4f} deg" for j, a in p["passive_final_deg"].items())
        ee = "" if "ee_final_m" not in p else f"final ee {p['ee_final_m'] * 1e3:.2f} mm, "
        path = "" if "path_max_m" not in p else f"path {p['path_max_m'] * 100:.3f} cm, "
        print(
            f"  physics, {name}: completed {p['completed']}, {ee}{path}{passive}, max |joint| "
            f"{p['max_abs_joint_deg']:.3f} deg (joint {p['worst_joint']}), peak {p['peak_tau_Nm']:.1f} N m, "
            f"max |tau_b|, |tau_P| {p['tau_b_P_max']:.1e}, momentum drift {p['momentum_drift_rel']:.1e} "
            f"(relative) / {p['momentum_drift_abs']:.1e} (absolute)",
            flush=True,
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="solves per knot count (median)")
    parser.add_argument("--knots", default="50,100", help="comma-separated knot counts")
    parser.add_argument("--scenario", default="track-ee-and-regulate")
    parser.add_argument(
        "--passive", type=int, default=None, help="one passive joint (default: the scenario's)"
    )
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    scenario = load_scenario(args.scenario)
    if args.passive is not None:
        scenario = dataclasses.replace(scenario, passive=(args.passive,))
    for knots in (int(k) for k in args.knots.split(",")):
        bench(scenario, knots, args.repeats)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
