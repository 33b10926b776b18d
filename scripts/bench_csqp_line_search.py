"""CSQP's line searches on one cell: the filter (fsjf's first CSQP solve), the merit search
with mim-solvers' default penalty (10), and the merit rescue
(:data:`~fsjf.motion.ocp_constrained.MERIT_PENALTY`), each from the same soft FDDP plan.

``python scripts/bench_csqp_line_search.py [--scenario NAME] [--passive J] [--target-deg DEG]
[--knots K] [--iterations N]``

Default: track-ee-and-regulate with joint 2 passive, its target 0 deg, 50 knots, with the
constraints and the task of ``fsjf run NAME --planner ocp``
(:func:`fsjf.scenarios.planners.ocp_hard.scenario_hard_constraints`).  For each search it
prints whether the plan is feasible, the SQP iterations, KKT, the gap and constraint norms,
the largest constraint violation and the wall time.  ``--iterations`` caps every search
(default :data:`~fsjf.motion.ocp_two_stage.RESCUE_ITERATIONS`).

Single core (BLAS pinned to one thread); one run each: a solve from a fixed start is
deterministic, and the wall times are the machine's.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402

from bench_cells import add_cell_arguments, constrained_cell  # noqa: E402

from fsjf.motion.ocp import plan_ocp  # noqa: E402
from fsjf.motion.ocp_constrained import MERIT_PENALTY, CsqpOptions, plan_ocp_constrained  # noqa: E402
from fsjf.motion.ocp_two_stage import RESCUE_ITERATIONS  # noqa: E402

#: (label, line-search options) compared, each from the same soft plan.
SEARCHES = (
    ("filter", {"filter_line_search": True}),
    ("merit, penalty 10", {"filter_line_search": False, "merit_penalty": 10.0}),
    (f"merit, penalty {MERIT_PENALTY:g}", {"filter_line_search": False, "merit_penalty": MERIT_PENALTY}),
)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_cell_arguments(parser)
    parser.add_argument("--iterations", type=int, default=RESCUE_ITERATIONS)
    args = parser.parse_args(argv)
    if args.knots < 1 or args.iterations < 1:
        parser.error(
            f"--knots {args.knots}, --iterations {args.iterations}: each must be a whole number >= 1"
        )
    cell = constrained_cell(args.scenario, args.passive, args.target_deg, args.knots)
    robot, partition, q0, v0, task, hard = cell.robot, cell.partition, cell.q0, cell.v0, cell.task, cell.hard
    print(f"{args.scenario}, joint {args.passive} passive -> {args.target_deg:g} deg, {task.knots} knots")
    soft = plan_ocp(robot, partition, q0, v0, task)
    print(f"soft: {soft.status.message} ({soft.status.wall_s:.1f} s)")
    for label, settings in SEARCHES:
        options = CsqpOptions(max_iterations=args.iterations, **settings)
        plan = plan_ocp_constrained(robot, partition, q0, v0, task, hard, warm_start=soft, options=options)
        st = plan.status
        worst = max((v, k) for k, v in st.violations.items() if k != "ee_path_norm_m")
        print(
            f"  {label}: feasible {st.feasible}, {st.iterations} SQP iterations, KKT {st.kkt:.2e}, "
            f"gap norm {st.gap_norm:.1e}, constraint norm {st.constraint_norm:.1e}, "
            f"largest violation {worst[0]:.2g} ({worst[1]}), {st.wall_s:.1f} s"
        )


if __name__ == "__main__":
    main()
