"""What finer knots do to a constrained plan that misses under the physics: one cell, its
plan at ``--knots`` (the two-stage solve of ``fsjf run``: soft FDDP, CSQP, the merit
rescue), then the same task at ``--fine`` knots warm-started from it
(:func:`fsjf.motion.ocp_fine.plan_fine`, as ``fsjf run --fine-knots``: a soft FDDP pass with
the path and limit weights raised, then CSQP with the merit line search).

``python scripts/bench_fine_knots.py [--scenario NAME] [--passive J] [--target-deg DEG]
[--knots K] [--fine F]``

Default: track-ee-and-regulate with joint 2 passive, 50 then 200 knots.  For each plan it
prints the solve (iterations, wall time, feasible by fsjf's rule), the plan's CoM off the
line the physics keeps it on (:func:`fsjf.sim.knot_defects.knot_defects`) and the verdict
of its execution on the physics (sampled Riccati feedback, as ``fsjf run``), target by
target.  One core (BLAS pinned to one thread); one run: the solves are deterministic, the
wall times are the machine's.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402

import numpy as np  # noqa: E402
from bench_cells import add_cell_arguments, constrained_cell  # noqa: E402

from fsjf.motion.ocp_constrained import CsqpOptions  # noqa: E402
from fsjf.motion.ocp_fine import FINE_LIMITS_WEIGHT, FINE_PATH_WEIGHT, plan_fine  # noqa: E402
from fsjf.motion.ocp_two_stage import RESCUE_ITERATIONS, plan_two_stage  # noqa: E402
from fsjf.scenarios.limit_targets import judge_limits  # noqa: E402
from fsjf.scenarios.planners.task_reference import ee_trajectory, sample_trajectory  # noqa: E402
from fsjf.scenarios.targets import judge_task, scenario_targets  # noqa: E402
from fsjf.sim.knot_defects import knot_defects  # noqa: E402
from fsjf.sim.ocp_execution import execute_ocp  # noqa: E402

#: Samples per second of the judged execution (as ``fsjf run``).
SAMPLES_PER_S = 30


def judged(cell, plan) -> str:
    """The plan's execution on the physics, judged against every target, in one line."""
    scenario, robot, partition = cell.scenario, cell.robot, cell.partition
    duration = scenario.duration_s
    t_eval = np.linspace(0.0, duration, int(round(duration * SAMPLES_PER_S)) + 1)
    physics = execute_ocp(robot, partition, plan, t_eval=t_eval)
    trajectory = (
        ee_trajectory(robot, scenario.plan, cell.q0, duration) if "ee_target_m" in scenario.plan else None
    )
    desired, rotation = sample_trajectory(trajectory, physics.t)
    entries = judge_task(physics, robot, partition, scenario_targets(scenario), desired, rotation)
    entries += judge_limits(robot, partition, physics, scenario)[1]
    shown = ", ".join(
        f"{e['name']} {e['error']:.3g}/{e['tolerance']:g} {'met' if e['met'] else 'MISSED'}" for e in entries
    )
    ran = "to the end" if physics.success else f"stopped at {physics.t[-1]:.3g} s"
    met = all(e["met"] for e in entries) and physics.success
    return f"physics ({ran}): {'MET' if met else 'missed'}: {shown}"


def report(label, cell, plan) -> None:
    st = plan.status
    drift = knot_defects(cell.robot, cell.partition, plan).max_com_drift_m
    print(
        f"{label}, {plan.task.knots} knots: {st.message} ({st.wall_s:.1f} s), feasible {getattr(st, 'feasible', None)}"
    )
    print(f"  plan CoM off its line: {100.0 * drift:.3g} cm; {judged(cell, plan)}", flush=True)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_cell_arguments(parser)
    parser.add_argument("--fine", type=int, default=200)
    args = parser.parse_args(argv)
    if min(args.knots, args.fine) < 1 or args.fine <= args.knots:
        parser.error(f"--knots {args.knots}, --fine {args.fine}: whole numbers >= 1, --fine > --knots")
    coarse = constrained_cell(args.scenario, args.passive, args.target_deg, args.knots)
    print(f"{args.scenario}, joint {args.passive} passive -> {args.target_deg:g} deg")
    stages = plan_two_stage(
        coarse.robot, coarse.partition, coarse.q0, coarse.v0, coarse.task, coarse.hard,
        options=CsqpOptions(max_iterations=RESCUE_ITERATIONS),
    )  # fmt: skip
    report("two-stage", coarse, stages.plan)
    fine = plan_fine(
        coarse.robot, coarse.partition, coarse.q0, coarse.v0, stages.plan, coarse.hard, args.fine
    )
    report(
        f"soft FDDP pass (path weight >= {FINE_PATH_WEIGHT:g}, limits >= {FINE_LIMITS_WEIGHT:g})",
        coarse,
        fine.soft,
    )
    report("CSQP, merit line search", coarse, fine.plan)


if __name__ == "__main__":
    main()
