"""The failure atlas: what each scenario can still do after each failure (issue 13).

A cell is one scenario run with one failure set (the free-swinging joints) and one planner
(:data:`~fsjf.scenarios.planners.planner_choice.PLANNERS`), judged under the zero-torque physics
(``summary["task"]``, :mod:`fsjf.scenarios.targets`).  Its ``status``:

- ``met``: every target met under the physics (``task_met``);
- ``infeasible``: impossible for any planner, decided before running: fewer active joints
  than task rows (``a = n - |failure set| < m``; eq 42's task Jacobian is m x a, so it
  cannot have full row rank), or an ee target outside the range of ``|ee - CoM|`` around
  the fixed system CoM, with the passive joints at their targets
  (:func:`fsjf.motion.reachability.check_ee_reachability`: beyond the reach bound it is
  proved; the range with joints held comes from a seeded multi-start local search, so a
  wider true range is not excluded);
- ``missed``: ran and missed a target; ``reason`` says why: first, where a passive joint
  keeps the ee's spin, the least ee turning its orientation tube needs (proved for every
  planner, but finite: :mod:`fsjf.motion.passive_spin`); where the task leaves no
  redundancy, what rules out exact tracking inside the joint range, or a task matrix
  singular everywhere, which does not (:mod:`fsjf.sim.exact_tracking`); no convergence (OCP not
  converged), dynamic singularity (task-pd ``near_singularity``), a run or a
  constrained solve (CSQP, the tube search) stopped by its wall-time budget, and the
  missed targets; or not run: the planner has no plan (``exact``
  without a first-order relation, on a task without a passive target);
- ``failed``: the cell raised, or its worker process died (``error``: the message); it
  never takes the other cells down.

The failure set replaces the scenario's ``passive`` list; the scenario's passive target,
when one value for all its passive joints (every shipped scenario: -30 or 0 deg), is
given to each joint of the set.  Cells are independent: each loads its own robot, so the
atlas is the same for any executor or job count (wall and CPU times aside), except for a
cell stopped by its wall-time budget (``max_wall_s``: the OCP solve's, and given again to
the OCP plan's execution on the physics; the run's simulations and solve together get
:data:`RUN_BUDGET_FACTOR` = 2 x it, so a cell takes at most about twice it): where it
stops depends on the machine's speed, and its reason says so.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from fsjf.analysis.executors import progress_bar, run_tasks
from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.child_call import cpu_seconds
from fsjf.motion.passive_spin import TurnBound
from fsjf.motion.reachability import check_ee_reachability
from fsjf.robot.model import Robot
from fsjf.scenarios.joint_inputs import initial_configuration, passive_targets_si, with_overrides
from fsjf.scenarios.limit_targets import is_limit_entry
from fsjf.scenarios.planners.planner_choice import PLANNERS
from fsjf.scenarios.runner import run_scenario, scenario_robot
from fsjf.scenarios.spec import Scenario
from fsjf.scenarios.studies.atlas_cache import CellCache, StoredCellFn, cell_key
from fsjf.scenarios.targets import entry_ratio, worst_entry
from fsjf.sim.budget import BUDGET_STATUS, GUARD_STATUS
from fsjf.sim.exact_tracking import ExactTracking
from fsjf.sim.knot_defects import COM_DRIFT_WARN_M, KNOT_DEFECT_WARN_DEG

#: The four planning scenarios of Section 5.1, the atlas's default rows.
DEFAULT_SCENARIOS = ("track-ee", "regulate-passive", "track-ee-and-regulate", "regulate-fixed-attitude")
STATUSES = ("met", "missed", "infeasible", "failed")
#: The ``reason_kinds`` a cell not met can carry.
REASONS = {
    "rows": "fewer active joints than task rows",
    "reach": "target outside the reachable workspace",
    "convergence": "no convergence",
    "singularity": "dynamic singularity",
    "spin": "a passive joint keeps the ee's spin (fsjf.motion.passive_spin)",
    "exact": "no exact tracking inside the joint range (fsjf.sim.exact_tracking)",
    "singular_task": "the task matrix is singular at every configuration (fsjf.sim.exact_tracking)",
    "budget": "wall-time budget ran out",
    "diverged": "the execution left the plan (its feedback no longer applies)",
    "coarse_knots": "the OCP's knots are coarse for its motion (fsjf.sim.knot_defects)",
    "nearly_feasible": "no constrained plan met every hard constraint; CSQP's last iterate ran "
    "(fsjf.scenarios.planners.ocp_near_feasible)",
    "no_plan": "the planner has no plan for this failure",
    "missed": "missed target(s)",
}
#: Task rows of each eq 42 row group (``passive``: one per passive joint).
ROW_SIZES = {"base_linear": 3, "base_angular": 3, "ee_linear": 3, "ee_angular": 3}
DEFAULT_CELL_WALL_S = 60.0  #: wall-time budget of one cell [s] (``fsjf atlas --max-wall-s``)
#: A cell's run may take this many times its budget: the OCP solve has the budget, and the
#: execution of its plan the budget again (measured: a solve that used its whole budget left
#: an execution sharing it 1e-9 s, and the cell was judged on a run stopped at t = 0).
RUN_BUDGET_FACTOR = 2.0


@dataclasses.dataclass(frozen=True)
class AtlasCell:
    """One cell: ``scenario`` with ``failure_set`` applied, run with ``planner``.

    ``robot``, ``ee_frame``, ``base`` are :func:`~fsjf.scenarios.runner.run_scenario`'s;
    ``max_wall_s`` [s] bounds its simulations, its OCP solve and the plan's execution.
    """

    scenario: Scenario
    failure_set: tuple[int, ...]
    planner: str
    robot: str | None = None
    ee_frame: str | None = None
    base: dict | None = None
    max_wall_s: float | None = DEFAULT_CELL_WALL_S


def cell_scenario(scenario: Scenario, failure_set, robot: Robot) -> Scenario:
    """``scenario`` with ``passive = failure_set`` on ``robot``, as ``fsjf run --passive`` does
    (:func:`fsjf.scenarios.joint_inputs.with_overrides`): its passive target for each of those
    joints (the same for each of its own joints, else an error) and, on an arm other than
    SSRMS, a shipped scenario starts at zero."""
    return with_overrides(scenario, robot, passive=tuple(failure_set), names={"passive": "--failures"})


def task_rows(scenario: Scenario) -> int:
    """m: the number of task rows of ``scenario`` with its failure set (eq 42)."""
    rows = scenario.plan["rows"] if scenario.kind == "plan" else ("passive",)
    return sum(len(scenario.passive) if r == "passive" else ROW_SIZES[r] for r in rows)


def build_cells(scenarios, failure_sets, planner: str, arm: Robot, **run) -> list:
    """Every (scenario, failure set) cell on ``arm`` (the loaded robot the cells run on; its
    joints, types and ranges shape the cells' scenarios), scenario-major; ``run``:
    :class:`AtlasCell`'s other fields (``robot``: how a worker names that robot)."""
    if planner not in PLANNERS:
        raise InvalidArgumentError("--planner", planner, ", ".join(PLANNERS))
    cells = []
    for sc in scenarios:
        if planner == "ocp" and sc.kind == "pd":
            raise InvalidArgumentError("--planner", planner, f"not ocp for the PD scenario {sc.name}")
        wall = run.get("max_wall_s", DEFAULT_CELL_WALL_S)
        if wall is not None and sc.kind == "plan":  # the OCP solve shares the cell's budget
            sc = dataclasses.replace(
                sc, ocp={**sc.ocp, "max_wall_s": min(sc.ocp.get("max_wall_s", wall), wall)}
            )
        cells += [AtlasCell(cell_scenario(sc, fs, arm), tuple(fs), planner, **run) for fs in failure_sets]
    return cells


def worst_target(entries: list[dict]) -> tuple[str | None, float | None]:
    """(name, ratio) of the worst verdict entry (:func:`fsjf.scenarios.targets.worst_entry`:
    error / tolerance, a joint limit's use); the ratio ``None`` when not judged, the name
    ``None`` without entries."""
    worst = worst_entry(entries)
    if worst is None:
        return None, None
    value = entry_ratio(worst)
    return worst["name"], (float(value) if math.isfinite(value) else None)


def _shown(entry: dict) -> str:
    value = entry_ratio(entry)
    if not math.isfinite(value):
        return f"{entry['name']} (not judged)"
    if is_limit_entry(entry):
        return f"{entry['name']} (joint {entry['at_joint']}: {value:.3g} x the limit)"
    return f"{entry['name']} ({value:.3g} x tolerance)"


#: Cell fields ``None`` until known (``worst_task_ratio``: without the joint-limit entries).
_UNKNOWN = (
    "planner", "planner_reason", "worst_target", "worst_ratio", "peak_active_torque_Nm", "solver_iterations",
    "worst_task_ratio", "limits_met", "task_rows", "reason", "error", "wall_s", "cpu_s",
    "smallest_feasible_tube_m", "tube_tolerance_m", "tube_search_stopped", "executed_plan",
)  # fmt: skip


def _record(cell: AtlasCell, status: str, **fields) -> dict:
    out = {
        "scenario": cell.scenario.name,
        "failure_set": list(cell.failure_set),
        "planner_requested": cell.planner,
        "status": status,
        "task_met": None if status == "failed" else status == "met",
        "reason_kinds": [],
        **dict.fromkeys(_UNKNOWN),
    }
    out.update(fields)
    return out


def infeasibility(cell: AtlasCell):
    """``(kind, detail)`` when the cell is infeasible for any planner (module docstring), else ``None``."""
    robot = scenario_robot(cell.scenario, cell.robot, cell.ee_frame, cell.base)
    active, rows = robot.n_joints - len(cell.failure_set), task_rows(cell.scenario)
    if active < rows:
        names = ", ".join(cell.scenario.plan.get("rows", ("passive",)))
        return "rows", f"{active} active joints < {rows} task rows ({names})"
    plan = cell.scenario.plan
    if plan.get("ee_target_m") is not None:
        targets = passive_targets_si(robot, cell.scenario)
        held = {} if targets is None else dict(zip(cell.failure_set, targets, strict=True))
        q0 = initial_configuration(robot, cell.scenario)
        duration = cell.scenario.duration_s
        report = check_ee_reachability(robot, q0, np.zeros(robot.nv), duration, plan["ee_target_m"], held)
        if not report.feasible:
            return "reach", report.reason
    return None


def planner_gap(cell: AtlasCell) -> str | None:
    """Why ``exact`` has no plan for the cell (no exact first-order relation, and eq 82's PD
    fallback needs a passive target the task lacks, e.g. track-ee), else ``None``."""
    plan = cell.scenario.plan
    if cell.planner != "exact" or cell.scenario.kind != "plan" or "passive_target" in plan:
        return None
    robot = scenario_robot(cell.scenario, cell.robot, cell.ee_frame, cell.base)
    partition = Partition.for_robot(robot, cell.failure_set)
    check = first_order_coupling(robot, partition, initial_configuration(robot, cell.scenario), "exact")
    if check.exists:
        return None
    return f"{check.reason}; its PD fallback (eq 82) needs a passive target, which {cell.scenario.name} has none of"


def classify(summary: dict) -> tuple[str, list[str], list[str]]:
    """``(status, reason_kinds, reasons)`` of a run's summary (``met`` or ``missed``)."""
    if summary["task_met"]:
        return "met", [], []
    kinds, reasons = [], []
    spin = summary.get("spin_bound")
    if spin:  # proved for every planner, so it comes first
        kinds.append("spin")
        reasons.append(f"{REASONS['spin']}: {TurnBound(**spin).in_words()}")
    exact = summary.get("exact_tracking")
    if exact and exact.get("rules_out_exact_tracking_in_range"):  # exact for exact tracking, any planner
        kinds.append("exact")
        reasons.append(f"{REASONS['exact']}: {ExactTracking.from_dict(exact).in_words()}")
    elif exact and exact.get("structural"):  # a fact about the task, not a proof that it fails
        kinds.append("singular_task")
        reasons.append(f"{REASONS['singular_task']}: {ExactTracking.from_dict(exact).in_words()}")
    if not summary["completed"]:
        # the simulator's own mark, not the warnings' words: a constrained run's warnings may
        # name a CSQP budget stop while the guard stopped its execution
        status = summary["status"]
        kinds.append(
            "diverged" if status == GUARD_STATUS else "budget" if status == BUDGET_STATUS else "missed"
        )
        reasons.append(f"the run did not complete: {summary['message']}")
    ocp = summary.get("ocp")
    defects = (ocp or {}).get("knot_defects", {})
    if defects.get("coarse"):  # the plan's own rule (fsjf.sim.knot_defects.KnotDefects.coarse)
        defect = defects["max_angle_deg"]
        kinds.append("coarse_knots")
        drift = defects.get("max_com_drift_m") or 0.0
        causes = [f"over one knot interval the physics ends {defect:.3g} deg from the plan"]
        if drift > COM_DRIFT_WARN_M:  # lead with the criterion that fired
            moved = (
                f"the plan moves the system CoM {100.0 * drift:.3g} cm off the line the physics keeps it on"
            )
            causes = [moved] + (causes if defect > KNOT_DEFECT_WARN_DEG else [])
        text = f"{REASONS['coarse_knots']}: {'; '.join(causes)}"
        reasons.append(text)
    if ocp is not None and not ocp.get("converged", True):
        kinds.append("convergence")
        if ocp.get("stopped_by_budget"):  # FDDP stopped by its budget (its status's own flag)
            kinds.append("budget")
        reasons.append(
            f"{REASONS['convergence']}: OCP not converged ({ocp.get('message')}, {ocp.get('iterations')} iterations)"
        )
    if ocp is not None and ocp.get("constrained") and not ocp.get("constrained_feasible", True):
        # the constrained solve found no plan: where its budget cut CSQP or the tube search
        # (its stop before a rung, or its last rung's own solve), the cell's verdict depends on
        # the machine's load, as where the budget cut the FDDP solve
        cut = constrained_budget_stops(ocp)
        if cut:
            if "budget" not in kinds:
                kinds.append("budget")
            reasons.append(f"{REASONS['budget']} in the constrained solve: {'; '.join(cut)}")
        if ocp.get("executed_plan") == "csqp-nearly-feasible":  # what ran instead, in its own words
            kinds.append("nearly_feasible")
            reasons.append(
                f"{REASONS['nearly_feasible']}: {(ocp.get('nearly_feasible') or {}).get('reason')}"
            )
    task_pd = summary.get("task_pd") or {}
    if task_pd.get("near_singularity"):
        kinds.append("singularity")
        reasons.append(f"{REASONS['singularity']}: sigma_min {task_pd.get('sigma_min')}")
    missed = [e for e in summary.get("task", []) if not e["met"]]
    if missed:
        kinds.append("missed")
        shown = ", ".join(_shown(e) for e in missed)
        reasons.append(f"missed {shown}")
    return "missed", kinds, reasons


def constrained_budget_stops(ocp: dict) -> list[str]:
    """The messages of the constrained solve's stages that its wall-time budget stopped, by
    their own records (``summary["ocp"]``): a solve whose status has ``stopped_by_budget``
    (the soft solve from rest, the homotopy's last step, CSQP or, where the merit rescue
    ran, both its solves, the tube search's last rung), and a homotopy or tube search that
    stopped before a step (their ``stopped``, set only by the budget)."""
    stages = ocp.get("stages") or {}
    hard_start = stages.get("hard_start") or {}
    homotopy = hard_start.get("homotopy") or {}
    steps = homotopy.get("steps") or []
    rungs = ocp.get("tube_search") or []
    rescue = stages.get("rescue") or {}
    csqp = (
        [rescue.get("filter") or {}, rescue.get("merit") or {}]
        if rescue.get("ran")
        else [stages.get("csqp") or {}]
    )
    solves = [
        (hard_start.get("from_rest") or stages.get("soft")) or {},
        steps[-1] if steps else {},
        *csqp,
        rungs[-1] if rungs and not ocp.get("tube_search_stopped") else {},
    ]
    cut = [s["message"] for s in solves if s.get("stopped_by_budget")]
    return cut + [m for m in (homotopy.get("stopped"), ocp.get("tube_search_stopped")) if m]


def run_cell(cell: AtlasCell) -> dict:
    """Run one cell and classify it, with its wall and CPU times [s]; a cell that raises is ``failed``.

    ``cpu_s`` counts the forked children the cell's solves ran in (:func:`cpu_seconds`), not
    only the worker's own process.
    """
    start, cpu = time.perf_counter(), cpu_seconds()
    try:
        record = _judged(cell)
    except Exception as exc:  # noqa: BLE001 - a failed cell is reported, never fatal
        record = failed_cell(cell, exc)
    return {**record, "wall_s": time.perf_counter() - start, "cpu_s": cpu_seconds() - cpu}


def _judged(cell: AtlasCell) -> dict:
    rows = task_rows(cell.scenario)
    blocked = infeasibility(cell)
    if blocked is not None:
        kind, detail = blocked
        return _record(
            cell, "infeasible", reason=f"{REASONS[kind]}: {detail}", reason_kinds=[kind], task_rows=rows
        )
    gap = planner_gap(cell)
    if gap is not None:
        reason = f"{REASONS['no_plan']}: {gap}"
        return _record(cell, "missed", reason=reason, reason_kinds=["no_plan"], task_rows=rows)
    run_wall = None if cell.max_wall_s is None else RUN_BUDGET_FACTOR * cell.max_wall_s
    s = run_scenario(
        cell.scenario, cell.planner, robot=cell.robot, ee_frame=cell.ee_frame, base=cell.base,
        max_wall_s=run_wall, ocp_overrides={"execution_max_wall_s": cell.max_wall_s},
    ).summary  # fmt: skip
    status, kinds, reasons = classify(s)
    entries = s.get("task", [])
    name, worst = worst_target(entries)
    extra = {k: s["task_pd"][k] for k in ("near_singularity", "sigma_min") if k in (s.get("task_pd") or {})}
    extra["worst_task_ratio"] = worst_target([e for e in entries if not is_limit_entry(e)])[1]
    extra["limits_met"] = all(e["met"] for e in entries if is_limit_entry(e))
    ocp = s.get("ocp") or {}
    if ocp.get("constrained"):
        extra["executed_plan"] = ocp.get("executed_plan")  # with or without a path tube
        if "ee_path_deviation" in {e["name"] for e in entries}:
            extra["smallest_feasible_tube_m"] = ocp.get("smallest_feasible_tube_m")
            extra["tube_tolerance_m"] = (ocp.get("constraints") or {}).get("ee_path_tolerance_m")
            extra["tube_search_stopped"] = ocp.get("tube_search_stopped")
    return _record(
        cell, status, planner=s["planner"], planner_reason=s.get("planner_reason"), worst_target=name,
        worst_ratio=worst, peak_active_torque_Nm=s["peak_active_torque_Nm"],
        solver_iterations=(s.get("ocp") or {}).get("iterations"), task_rows=rows,
        reason="; ".join(reasons) or None, reason_kinds=kinds, completed=bool(s["completed"]), **extra,
    )  # fmt: skip


def failed_cell(cell: AtlasCell, exc: BaseException) -> dict:
    """The ``failed`` record of a cell that raised ``exc`` (or whose worker died)."""
    return _record(cell, "failed", error=f"{type(exc).__name__}: {exc}")


def run_atlas(
    cells: list, *, executor=None, jobs: int | None = 1, progress: bool = False, cell_fn=run_cell,
    cache: CellCache | None = None,
):  # fmt: skip
    """Every cell on ``executor`` or ``jobs`` local processes, in cell order (a tqdm bar on
    stderr with ``progress``); a cell that raises or whose worker dies is ``failed``.

    With ``cache`` (:mod:`fsjf.scenarios.studies.atlas_cache`) a cell whose record is stored
    there is not run: its stored record comes back with ``cached: True``; the others run, and
    each one that does not fail is stored by its worker as it finishes.  Every record carries
    ``cached`` (``False``: it ran now).
    """
    keys = [None if cache is None else cell_key(c) for c in cells]
    stored = [None if key is None else cache.load(key) for key in keys]
    todo = [i for i, record in enumerate(stored) if record is None]
    if cache is None:
        tasks, fn, on_error = [cells[i] for i in todo], cell_fn, failed_cell
    else:
        tasks, fn = [(keys[i], cells[i]) for i in todo], StoredCellFn(cell_fn, cache)
        on_error = lambda task, exc: failed_cell(task[1], exc)  # noqa: E731
    with progress_bar(len(cells), progress, "atlas") as bar:
        bar.unit = "cell"
        bar.update(len(cells) - len(todo))
        ran = run_tasks(
            tasks, fn, executor=executor, jobs=jobs, progress=lambda _: bar.update(), on_error=on_error
        )
    records = [None if record is None else {**record, "cached": True} for record in stored]
    for i, record in zip(todo, ran, strict=True):
        records[i] = {**record, "cached": False}
    return records


__all__ = [
    "DEFAULT_CELL_WALL_S", "DEFAULT_SCENARIOS", "REASONS", "STATUSES", "AtlasCell", "build_cells", "cell_scenario",
    "classify", "failed_cell", "infeasibility", "planner_gap", "run_atlas", "run_cell", "task_rows",
    "worst_target",
]  # fmt: skip
