"""Hard starts for the constrained OCP (issue 23, item 4): do continuations reach a feasible
CSQP plan where the two-stage solve (soft FDDP, then CSQP) does not?

``python scripts/bench_hard_starts.py [--scenario NAME] [--passive J] [--target-deg DEG]
[--knots K] [--steps N]``

Default: track-ee-and-regulate with joint 4 passive, its target -135 deg, 50 knots.  The
constraints and the task are those of ``fsjf run NAME --planner ocp``
(:func:`fsjf.scenarios.planners.ocp_hard.scenario_hard_constraints`).  Four starts, each
printed step by step (feasible, SQP iterations, KKT, gap norm, wall time):

1. **two-stage**: the default (soft FDDP with a velocity cost, then CSQP from it);
2. **passive-target homotopy**: the two-stage solve with the passive target moved
   1/N of the way from its start angle, then CSQP from each feasible plan with the target
   moved on, N steps in all (stops at the first infeasible step);
3. **tube continuation**: CSQP from the soft plan with the ee tube wide enough to hold that
   plan (1.2 x its largest deviation / the box fraction), then halved step by step down to
   the task's tolerance, each from the previous feasible plan;
4. **soft homotopy** (``[ocp] hard_start = "homotopy"``,
   :mod:`fsjf.motion.ocp_homotopy`): where the soft solve from rest does not converge,
   FDDP along the passive target at 0, 25, 50, 75 and 100 % of its swing, each step from
   the last, then CSQP from its plan where it converged.

``--only 1,4`` runs some of them (``fsjf run`` uses the task's own knots: give them with
``--knots``, e.g. 100 for track-ee-and-regulate).

Single core (BLAS pinned to one thread); one run each (a continuation is a sequence of
solves, not a repeatable kernel).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

from bench_cells import add_cell_arguments, constrained_cell  # noqa: E402

from fsjf.motion.ocp import plan_ocp  # noqa: E402
from fsjf.motion.ocp_constrained import plan_ocp_constrained  # noqa: E402
from fsjf.motion.ocp_constraints import plan_violations  # noqa: E402
from fsjf.motion.ocp_two_stage import plan_two_stage  # noqa: E402


def _line(label: str, plan) -> bool:
    st = plan.status
    print(
        f"  {label}: feasible {st.feasible}, {st.iterations} SQP iterations, KKT {st.kkt:.2e}, "
        f"gap norm {st.gap_norm:.1e}, {st.wall_s:.1f} s"
    )
    return bool(st.feasible)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_cell_arguments(parser, passive=4, target_deg=-135.0)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--only", default="1,2,3,4", help="which starts to run, e.g. 1,4")
    args = parser.parse_args()
    only = {x.strip() for x in args.only.split(",")}
    if not only <= {"1", "2", "3", "4"}:
        parser.error(f"--only {args.only!r}: expected some of 1,2,3,4 (comma-separated)")
    only = {int(x) for x in only}
    cell = constrained_cell(args.scenario, args.passive, args.target_deg, args.knots)
    robot, partition, q0, v0, task, hard = cell.robot, cell.partition, cell.q0, cell.v0, cell.task, cell.hard
    joint = args.passive
    print(f"{args.scenario}, joint {joint} passive -> {args.target_deg:g} deg, {task.knots} knots")

    if 1 in only:
        two_stage(robot, partition, q0, v0, task, hard)
    if 2 in only:
        passive_steps(robot, partition, q0, v0, task, hard, joint, args.steps)
    if 3 in only:
        tube_continuation(robot, partition, q0, v0, task, hard)
    if 4 in only:
        soft_homotopy(robot, partition, q0, v0, task, hard)


def two_stage(robot, partition, q0, v0, task, hard) -> None:
    print("1. two-stage")
    start = time.perf_counter()
    two = plan_two_stage(robot, partition, q0, v0, task, hard)
    print(f"  soft: {two.soft.status.message} ({two.soft.status.wall_s:.1f} s)")
    _line("CSQP", two.plan)
    print(f"  total {time.perf_counter() - start:.1f} s")


def passive_steps(robot, partition, q0, v0, task, hard, joint, steps) -> None:
    print(f"2. passive-target homotopy, {steps} steps")
    start = time.perf_counter()
    theta0, target = q0[robot.q_index(joint)], task.passive_targets_rad[joint]
    previous = None
    for step in range(1, steps + 1):
        angle = theta0 + step / steps * (target - theta0)
        step_task = dataclasses.replace(task, passive_targets_rad={joint: angle})
        label = f"target {math.degrees(angle):.1f} deg"
        if previous is None:
            stages = plan_two_stage(robot, partition, q0, v0, step_task, hard)
            print(f"  soft at {label}: {stages.soft.status.message}")
            plan = stages.plan
        else:
            plan = plan_ocp_constrained(robot, partition, q0, v0, step_task, hard, warm_start=previous)
        if not _line(label, plan):
            break
        previous = plan
    print(f"  total {time.perf_counter() - start:.1f} s")


def tube_continuation(robot, partition, q0, v0, task, hard) -> None:
    print("3. tube continuation from the soft plan")
    start = time.perf_counter()
    soft = plan_ocp(robot, partition, q0, v0, task)
    deviation = plan_violations(robot, soft.xs, soft.us, task, hard, soft.tau_lb, soft.tau_ub)[
        "ee_path_norm_m"
    ]
    tube = max(1.2 * deviation / hard.ee_box_fraction, hard.ee_path_tolerance_m)
    print(f"  soft: {soft.status.message}; its ee leaves the path by {deviation:.3g} m")
    previous = soft
    while True:
        widened = dataclasses.replace(hard, ee_path_tolerance_m=tube)
        plan = plan_ocp_constrained(robot, partition, q0, v0, task, widened, warm_start=previous)
        if not _line(f"tube {tube:.3g} m", plan) or tube <= hard.ee_path_tolerance_m:
            break
        previous, tube = plan, max(0.5 * tube, hard.ee_path_tolerance_m)
    print(f"  total {time.perf_counter() - start:.1f} s")


def soft_homotopy(robot, partition, q0, v0, task, hard) -> None:
    print("4. soft homotopy on the passive targets, then CSQP")
    start = time.perf_counter()
    stages = plan_two_stage(robot, partition, q0, v0, task, hard, hard_start="homotopy")
    rest = stages.soft if stages.from_rest is None else stages.from_rest
    print(f"  soft from rest: {rest.status.message} ({rest.status.wall_s:.1f} s)")
    for step in [] if stages.homotopy is None else stages.homotopy.steps:
        print(f"  step at {step['fraction']:g} of the swing: {step['message']} ({step['wall_s']:.1f} s)")
    start_from = stages.hard_start()["warm_start_from"]
    violations = stages.plan.status.violations
    broken = {k: f"{v:.3g}" for k, v in violations.items() if v > 0 and k != "ee_path_norm_m"}
    _line(f"CSQP from the {start_from} plan", stages.plan)
    print(f"  CSQP's plan breaks {broken or 'nothing'} (SI units)")
    print(f"  total {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
