"""OCP benchmark (issue 12): solve time per 40 s scenario, RK4 vs Euler knots, open loop vs feedback.

``python scripts/bench_ocp.py [--repeats N] [--knots K]`` (also ``python scripts/bench.py --ocp``).

For each case (scenario settings: RK4 knots, joint barrier at +-179 deg, the light base):

- ``j1``: joint 1 passive, -50 -> -30 deg (regulate-passive with ``--passive 1``; its 50 knots);
- ``j1+j4``: regulate-passive, joints 1 and 4 passive, both -> -30 deg (its 50 knots);
- ``j1+j4-100``: the same with 100 knots (the library default), for the knot choice's ratio;
- ``j4-ee``: track-ee-and-regulate with joint 4 passive -> -135 deg, ee target at the end
  only, no joint barrier, 100 knots (the feasible variant; the scenario's 0 deg is infeasible, see
  fsjf.motion.reachability);
- ``tear``: track-ee-and-regulate as shipped (joint 1 -> 0 deg, ee along the line to
  (4, 2, 3) m; 100 knots, joint rates within 0.5 rad/s), what ``auto`` runs there;
  ``tear-50``: the same with 50 knots;
- ``rfa``: regulate-fixed-attitude as shipped (joint 1 -> 0 deg, base attitude held; its 50
  knots and tolerance-scaled base weight); ``rfa-100``: the same with 100 knots;

it prints the median solve time [s] on one core (BLAS pinned to one thread), the iterations,
whether the solver converged, and the final errors under fsjf's physics (pin.aba + DOP853,
tolerance 1e-12) for the held Riccati feedback and for open loop, their ratio, and the
relative momentum drift.  For j1 and j1+j4 it repeats the solve with Euler knots and prints
the ratio of solve times and the plan's momentum drift (RK4 conserves it, Euler does not).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402

import numpy as np  # noqa: E402

from fsjf.coupling.partition import Partition  # noqa: E402
from fsjf.motion.ocp import plan_ocp  # noqa: E402
from fsjf.scenarios.joint_inputs import passive_targets_si  # noqa: E402
from fsjf.scenarios.planners.ocp_task import ocp_task_from_scenario  # noqa: E402
from fsjf.scenarios.runner import initial_configuration, scenario_robot  # noqa: E402
from fsjf.scenarios.spec import load_scenario, with_passive_target  # noqa: E402
from fsjf.sim.monitors import relative_momentum_drift  # noqa: E402
from fsjf.sim.ocp_execution import execute_ocp  # noqa: E402
from fsjf.sim.replay import ee_positions  # noqa: E402


def cases():
    rp = load_scenario("regulate-passive")
    j1 = with_passive_target(dataclasses.replace(rp, passive=(1,)), (-30.0,), ("deg",))
    te = load_scenario("track-ee-and-regulate")
    # the feasible variant as measured in the README: the ee target at the end only (no
    # running line, which joint 4's swing makes very costly) and no joint barrier
    j4 = with_passive_target(
        dataclasses.replace(te, passive=(4,), ocp={"position_bound_deg": 720.0, "weights": {"ee_path": 0.0}}),
        (-135.0,),
        ("deg",),
    )
    rp100 = dataclasses.replace(rp, ocp={**rp.ocp, "knots": 100})
    rfa = load_scenario("regulate-fixed-attitude")
    rfa100 = dataclasses.replace(rfa, ocp={**rfa.ocp, "knots": 100})
    tear50 = dataclasses.replace(te, ocp={**te.ocp, "knots": 50})
    return {
        "j1": j1, "j1+j4": rp, "j1+j4-100": rp100, "j4-ee": j4, "tear": te, "tear-50": tear50,
        "rfa": rfa, "rfa-100": rfa100,
    }  # fmt: skip


def relative_drift(robot, qs, vs) -> float:
    """Relative momentum drift (:func:`fsjf.sim.monitors.relative_momentum_drift`)."""
    return relative_momentum_drift(robot, qs, vs)[0]


def errors(robot, scenario, q) -> tuple[float, float | None]:
    """(max passive error [deg], ee error [m] or None) at configuration q."""
    targets = passive_targets_si(robot, scenario)  # SSRMS: every joint revolute
    passive = max(
        abs(math.degrees(q[robot.q_index(j)] - t)) for j, t in zip(scenario.passive, targets, strict=True)
    )
    ee = None
    if "ee_target_m" in scenario.plan:
        ee = float(np.linalg.norm(ee_positions(robot, q[None])[0] - np.asarray(scenario.plan["ee_target_m"])))
    return passive, ee


def bench_case(name, scenario, repeats: int, overrides: dict) -> dict:
    robot = scenario_robot(scenario)
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    task = ocp_task_from_scenario(robot, scenario, q0, overrides)
    plans = [plan_ocp(robot, partition, q0, np.zeros(robot.nv), task) for _ in range(repeats)]
    plan = plans[-1]
    row = {
        "case": name,
        "knots": task.knots,
        "integrator": task.integrator,
        "solve_s": statistics.median(p.status.wall_s for p in plans),
        "iterations": plan.status.iterations,
        "converged": plan.status.converged,
        "plan_drift": relative_drift(robot, plan.q, plan.v),
    }
    for feedback in (True, False):
        res = execute_ocp(robot, partition, plan, feedback=feedback)
        key = "feedback" if feedback else "open"
        row[key] = errors(robot, scenario, res.q[-1])
        row[key + "_drift"] = relative_drift(robot, res.q, res.v)
        row[key + "_tau_bp_max"] = float(
            np.abs(np.hstack([res.tau[:, :6], res.tau[:, partition.passive_indices]])).max()
        )
    return row


def _fmt(err) -> str:
    passive, ee = err
    return f"{passive:.2e} deg" + ("" if ee is None else f", ee {ee * 1e3:.3g} mm")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="solves per case (median)")
    parser.add_argument("--knots", type=int, default=None, help="knots (default: each case's own)")
    parser.add_argument("--cases", default="j1,j1+j4,j1+j4-100,j4-ee", help="comma-separated cases")
    args = parser.parse_args(argv)
    all_cases = cases()
    rows = {}
    for name in args.cases.split(","):
        for integrator in ("rk4", "euler") if name in ("j1", "j1+j4") else ("rk4",):
            row = bench_case(
                name, all_cases[name], args.repeats, {"knots": args.knots, "integrator": integrator}
            )
            rows[name, integrator] = row
            fb, ol = row["feedback"], row["open"]
            print(
                f"{name:6s} {integrator:5s} {row['knots']} knots: solve {row['solve_s']:.2f} s (median of "
                f"{args.repeats}), {row['iterations']} iterations, converged {row['converged']}; plan momentum "
                f"drift {row['plan_drift']:.1e}",
                flush=True,
            )
            ratio = ol[0] / fb[0] if fb[0] > 0 else float("inf")
            print(
                f"        final error under physics: feedback {_fmt(fb)}, open loop {_fmt(ol)} (open/feedback "
                f"{ratio:.3g}); executed momentum drift {row['feedback_drift']:.1e}; max |tau_b|, |tau_P| "
                f"{row['feedback_tau_bp_max']:.1e}",
                flush=True,
            )
        if (name, "euler") in rows:
            rk, eu = rows[name, "rk4"], rows[name, "euler"]
            print(
                f"        RK4 / Euler: solve time {rk['solve_s'] / eu['solve_s']:.3g}, plan momentum drift "
                f"{rk['plan_drift']:.1e} / {eu['plan_drift']:.1e}, feedback error {_fmt(rk['feedback'])} / "
                f"{_fmt(eu['feedback'])}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
