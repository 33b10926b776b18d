"""The paper's Section 5 task scenarios as data (one TOML file each) and their loader.

Schema (every scenario)::

    name, title, section          strings (the title without the failure set: the summary
                                  appends the one that ran, e.g. "joint 4 passive")
    kind = "plan" | "pd"          first-order plan + physics replay, or second-order PD
    duration_s                    > 0 [s]
    passive = [j, ...]            free-swinging joints (1-based)
    q0_deg = [...]                initial joint angles [deg], one per arm joint; or
    q0 = ["-50 deg", "0.2 m", ...]   the same with a unit on each value (deg or rad for a
                                  revolute joint, m or mm for a prismatic one)
    base_pose = [x, y, z, roll, pitch, yaw]   [m, deg], optional (default zeros)
    [base] mass_kg, inertia_diag_kg_m2        optional override of the URDF's base (both or neither)

    [plan]  (kind = "plan")       task (see TASKS), rows (eq 42 row names), profile
                                  ("quartic" | "quintic"), feedback_gain [1/s], steps,
                                  and per task: passive_target_deg (or passive_target with
                                  units, as q0), path ("arc"|"line"),
                                  ee_target_m, ee_mid_m, ee_target_rpy_deg; damping
                                  (damped least squares, default 0); limit_weighting
                                  (true: joint-limit weighted least-norm rates in the
                                  first-order plans, fsjf.motion.joint_range; default false)
    [fallback] kp, kd, null_space_damping   (optional) PD gains of the second-order
                                  fallback, and eq 78's zeta = -c thetadot_A
    [ocp]   (optional)            the optimal-control planner's settings: knots or
                                  knot_interval_s [s], integrator ("rk4" | "euler"),
                                  tau_max_Nm, velocity_bound_rad_s, position_bound_deg,
                                  max_iterations, max_wall_s, warm_start ("rest" |
                                  "first-order"), refine (bool, default true: re-solve
                                  coarse knots, fsjf.scenarios.planners.ocp_task),
                                  hard_constraints (bool, default true: the two-stage
                                  solve, ...planners.ocp_hard; false: soft FDDP alone),
                                  hard_start ("rest" | "homotopy", ...motion.ocp_homotopy),
                                  fine_knots (opt-in, ...planners.ocp_fine_task),
                                  and [ocp.weights] (OcpWeights)
    [task_pd] (optional)          --planner task-pd / ocp+task-pd: kp [1/s^2], kd [1/s],
                                  weights (each a number or a table {row block: number}),
                                  damping, singular_threshold, max_damping,
                                  null_space_damping [1/s], posture_gain [1/s^2], metric
                                  (fsjf.motion.task_pd.TaskPD)
    [pd]    (kind = "pd")         passive_target_deg (or passive_target with units), kp [1/s^2],
                                  kd [1/s], settle_band_deg (settle_band_m for a prismatic joint),
                                  null_space_damping (eq 78's zeta = -c thetadot_A; default 0:
                                  eq 82 as printed; auto's joint-range term's c, planners.pd_task)
    [targets]                     tolerances (> 0) of the targets the physics must meet
                                  (see TARGET_KEYS; :mod:`fsjf.scenarios.targets` judges them):
                                  the task implies its targets, with default tolerances where
                                  a key is absent; a key the task does not imply adds a target
    [limits]  effort_Nm, velocity_rad_s   (optional) tighten every joint's effort [N m] and
                                  velocity [rad/s] limits; every run is judged against the
                                  robot's limits (:mod:`fsjf.scenarios.limit_targets`)
    max_wall_s                    wall-time budget [s] of the run's simulations (optional,
                                  default DEFAULT_MAX_WALL_S)
    locked, [[events]], [recovery], [detect]   joint-mode events (:mod:`fsjf.scenarios.events.event_spec`)

Every number must be finite (a NaN or inf target is refused by name).  Per-joint values
(q0, passive targets) are held in their joints' display units, ``"deg"`` or ``"m"``
(:mod:`fsjf.robot.joint_units`), with the unit of each; whether a unit fits its joint (an
angle for a revolute joint, a length for a prismatic one) and whether the value lies in the
joint's range is checked once the robot is known (:mod:`fsjf.scenarios.joint_inputs`).

Errors name the file and the key (:class:`~fsjf.errors.ScenarioError`).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

from fsjf.errors import InvalidArgumentError, ScenarioError, UnknownScenarioError
from fsjf.robot.joint_units import parse_joint_value
from fsjf.scenarios.events.event_spec import check_events, parse_events
from fsjf.scenarios.spec_tables import (  # noqa: F401  (re-exported)
    INTEGRATORS,
    OCP_WEIGHTS,
    TASK_PD_KEYS,
    WARM_STARTS,
    _Reader,
    ocp_table,
    task_pd_table,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

KINDS = ("plan", "pd")
TASKS = ("track-ee", "regulate-passive", "track-ee-and-regulate", "regulate-fixed-attitude")
PROFILES = ("quartic", "quintic")
PATHS = ("arc", "line")
#: ``[targets]`` keys: the tolerance of each kind of target, in the key's unit.
TARGET_KEYS = (
    "ee_final_position_m",
    "ee_path_deviation_m",
    "ee_final_orientation_deg",
    "ee_orientation_path_deviation_deg",
    "passive_final_deg",
    "passive_final_m",
    "base_attitude_change_deg",
)
#: Default wall-time budget of a scenario's simulations [s].
DEFAULT_MAX_WALL_S = 120.0


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (the module docstring gives the TOML schema).

    Attributes:
        name, title, section: what it is (``section``: the paper's section).
        kind: ``"plan"`` (first-order plan + physics replay) or ``"pd"`` (eq 82 closed loop).
        duration_s: the run's length [s].
        passive: the free-swinging joints (1-based).
        q0: (n,) initial joint values, each in ``q0_units``.
        q0_units: (n,) ``"deg"`` (revolute joints) or ``"m"`` (prismatic joints).
        base_pose: (6,) base position [m] and roll, pitch, yaw [deg].
        base_mass_kg: m_0 override [kg] or ``None``; with ``base_inertia_diag_kg_m2``
            (3,) [kg m^2] (both or neither).
        plan, fallback, pd: the task tables (gains [1/s], [1/s^2]; ee targets [m]); a passive
            target is ``passive_target`` (p,) in the units ``passive_target_units`` (p,)
            (``"deg"`` or ``"m"``), one per passive joint.
        targets: tolerances of the task's targets (``[targets]``).
        limits: ``{"effort_Nm": N m, "velocity_rad_s": rad/s}`` tightening the robot's
            limits for every joint (``[limits]``; never loosening them).
        source: the file it came from.
        events, locked, recovery: joint-mode events (dicts), joints braked at the start and
            the ``[recovery]`` table (:mod:`fsjf.scenarios.events.event_spec`).
        ocp, task_pd: the ``[ocp]`` and ``[task_pd]`` tables (only the keys given).
    """

    name: str
    title: str
    section: str
    kind: str
    duration_s: float
    passive: tuple[int, ...]
    q0: tuple[float, ...]
    q0_units: tuple[str, ...] = ()
    base_pose: tuple[float, ...] = (0.0,) * 6
    base_mass_kg: float | None = None
    base_inertia_diag_kg_m2: tuple[float, ...] | None = None
    plan: dict = field(default_factory=dict)
    fallback: dict = field(default_factory=dict)
    pd: dict = field(default_factory=dict)
    targets: dict = field(default_factory=dict)
    limits: dict = field(default_factory=dict)
    max_wall_s: float = DEFAULT_MAX_WALL_S
    source: str = ""
    ocp: dict = field(default_factory=dict)
    events: tuple = ()
    locked: tuple[int, ...] = ()
    recovery: dict = field(default_factory=dict)
    task_pd: dict = field(default_factory=dict)


def scenario_dir():
    """The folder (an importlib resource) that holds the shipped scenario TOML files."""
    return resources.files("fsjf.scenarios")


def known_scenarios() -> list[str]:
    """The names of the shipped scenarios (Section 5's tasks).

    Returns:
        Sorted names, e.g. ``"pd-regulate"`` (no physical quantities).
    """
    return sorted(p.name[: -len(".toml")] for p in scenario_dir().iterdir() if p.name.endswith(".toml"))


def _check_joint_list(reader: _Reader, key: str) -> tuple[int, ...]:
    value = reader.get(key, kind=list)
    if not value or not all(isinstance(j, int) and not isinstance(j, bool) and j >= 1 for j in value):
        raise reader.fail(key, f"expected a non-empty list of joint numbers >= 1, got {value!r}")
    return tuple(value)


_TOP_KEYS = (
    "name title section kind duration_s passive q0_deg q0 base_pose base plan fallback pd targets limits "
)
_TOP_KEYS += "max_wall_s ocp task_pd events locked recovery detect"
#: The keys each table may hold; any other key is a typo and is refused by name.
ALLOWED_KEYS = {
    "": set(_TOP_KEYS.split()),
    "base": {"mass_kg", "inertia_diag_kg_m2"},
    "plan": {
        "task",
        "rows",
        "profile",
        "feedback_gain",
        "steps",
        "damping",
        "limit_weighting",
        "passive_target_deg",
        "passive_target",
        "path",
        "ee_target_m",
        "ee_mid_m",
        "ee_target_rpy_deg",
    },
    "fallback": {"kp", "kd", "null_space_damping"},
    "pd": {
        "passive_target_deg",
        "passive_target",
        "kp",
        "kd",
        "settle_band_deg",
        "settle_band_m",
        "null_space_damping",
    },
    "targets": set(TARGET_KEYS),
    "limits": {"effort_Nm", "velocity_rad_s"},
    "ocp": set(
        "knots knot_interval_s integrator tau_max_Nm velocity_bound_rad_s position_bound_deg max_iterations "
        "max_wall_s warm_start hard_start refine hard_constraints fine_knots weights".split()
    ),
    "task_pd": set(TASK_PD_KEYS),
}


def _check_keys(data: dict, source: str) -> None:
    for table, allowed in ALLOWED_KEYS.items():
        values = data if table == "" else data.get(table, {})
        if not isinstance(values, dict):
            continue
        for key in values:
            if key not in allowed:
                name = key if table == "" else f"{table}.{key}"
                raise ScenarioError(
                    f"scenario {source}: key {name!r}: unknown; allowed: {', '.join(sorted(allowed))}"
                )


#: ``[targets]`` keys -> the task values their target needs (any one of them).
_TARGET_NEEDS = {
    "ee_final_position_m": ("ee_target_m",),
    "ee_path_deviation_m": ("path",),
    "ee_final_orientation_deg": ("ee_target_rpy_deg",),
    "ee_orientation_path_deviation_deg": ("ee_target_rpy_deg",),
    "passive_final_deg": ("passive_target",),
    "passive_final_m": ("passive_target",),
}


def _check_target_keys(targets: _Reader, plan: dict, pd: dict) -> None:
    """Refuse a tolerance whose target the task does not define (e.g. an ee tolerance without an ee target)."""
    for key, needs in _TARGET_NEEDS.items():
        if key in targets.data and not any(n in plan or n in pd for n in needs):
            raise targets.fail(key, f"this task has no {' or '.join(needs)} to judge it against")


def scenario_from_dict(data: dict, source: str = "<dict>") -> Scenario:
    """Validate a scenario table (the schema of the module docstring)."""
    _check_keys(data, source)
    top = _Reader(data, source)
    kind = top.choice("kind", KINDS)
    passive = _check_joint_list(top, "passive")
    base = top.table("base")
    plan_table, pd_table, fallback_table = {}, {}, {}
    if kind == "plan":
        plan = top.table("plan", required=True)
        task = plan.choice("task", TASKS)
        plan_table = {
            "task": task,
            "rows": tuple(plan.get("rows", kind=list)),
            "profile": plan.choice("profile", PROFILES, "quartic"),
            "feedback_gain": plan.number("feedback_gain", 1.0, non_negative=True),
            "steps": int(plan.number("steps", 400, positive=True)),
            "damping": plan.number("damping", 0.0, non_negative=True),
            "limit_weighting": plan.get("limit_weighting", False, kind=bool),
        }
        if task != "track-ee":
            plan_table.update(_passive_target(plan, len(passive)))
        if task in ("track-ee", "track-ee-and-regulate"):
            plan_table["path"] = plan.choice("path", PATHS)
            plan_table["ee_target_m"] = plan.numbers("ee_target_m", length=3)
            if plan_table["path"] == "arc":
                plan_table["ee_mid_m"] = plan.numbers("ee_mid_m", length=3)
        if task == "track-ee":
            plan_table["ee_target_rpy_deg"] = plan.numbers("ee_target_rpy_deg", length=3)
        fallback = top.table("fallback")
        if fallback.data:
            fallback_table = {
                "kp": fallback.number("kp", non_negative=True),
                "kd": fallback.number("kd", non_negative=True),
                "null_space_damping": fallback.number("null_space_damping", 0.0, non_negative=True),
            }
    else:
        pd = top.table("pd", required=True)
        pd_table = {
            **_passive_target(pd, len(passive)),
            "kp": pd.number("kp", non_negative=True),
            "kd": pd.number("kd", non_negative=True),
            "settle_band_deg": pd.number("settle_band_deg", 0.1, positive=True),
            "settle_band_m": pd.number("settle_band_m", 0.001, positive=True),
            "null_space_damping": pd.number("null_space_damping", 0.0, non_negative=True),
        }
    mass = base.number("mass_kg", None, positive=True)
    inertia = base.numbers("inertia_diag_kg_m2", None, length=3)
    if (mass is None) != (inertia is None):
        given, missing = (
            ("mass_kg", "inertia_diag_kg_m2") if inertia is None else ("inertia_diag_kg_m2", "mass_kg")
        )
        raise base.fail(
            given,
            f"given without base.{missing}: give both (else the URDF's {missing.split('_')[0]} would be "
            "kept silently), e.g. mass_kg = 100.0 and inertia_diag_kg_m2 = [100.0, 100.0, 100.0]",
        )
    q0, q0_units = joint_values(top, "q0")
    targets = top.table("targets")
    _check_target_keys(targets, plan_table, pd_table)
    limits = top.table("limits")
    return Scenario(
        name=top.get("name", kind=str),
        title=top.get("title", "", kind=str),
        section=top.get("section", "", kind=str),
        kind=kind,
        duration_s=top.number("duration_s", positive=True),
        passive=passive,
        q0=q0,
        q0_units=q0_units,
        base_pose=top.numbers("base_pose", [0.0] * 6, length=6),
        base_mass_kg=mass,
        base_inertia_diag_kg_m2=inertia,
        plan=plan_table,
        fallback=fallback_table,
        pd=pd_table,
        targets={key: targets.number(key, positive=True) for key in TARGET_KEYS if key in targets.data},
        limits={
            key: limits.number(key, positive=True)
            for key in ("effort_Nm", "velocity_rad_s")
            if key in limits.data
        },
        max_wall_s=top.number("max_wall_s", DEFAULT_MAX_WALL_S, positive=True),
        source=source,
        ocp=ocp_table(top),
        task_pd=task_pd_table(top),
        **_events_of(data, source, len(q0)),
    )


def joint_values(reader: _Reader, name: str, length: int | None = None) -> tuple[tuple, tuple]:
    """``(values, units)`` of a per-joint key given as ``<name>_deg = [numbers]`` (degrees) or
    ``<name> = ["-30 deg", "0.1 m", ...]`` (each with its unit; :func:`parse_joint_value`),
    exactly one of the two; values in display units (``deg`` | ``m``)."""
    deg_key = f"{name}_deg"
    if deg_key in reader.data and name in reader.data:
        raise reader.fail(name, f"given together with {deg_key}: give one of them")
    if name not in reader.data:
        values = reader.numbers(deg_key, length=length)
        return values, ("deg",) * len(values)
    raw = reader.get(name, kind=list)
    if length is not None and len(raw) != length:
        raise reader.fail(name, f"expected {length} values with units, got {len(raw)}")
    try:
        pairs = [parse_joint_value(f"{name}[{k}]", text) for k, text in enumerate(raw)]
    except InvalidArgumentError as exc:
        raise reader.fail(name, str(exc)) from None
    return tuple(v for v, _ in pairs), tuple(u for _, u in pairs)


def _passive_target(reader: _Reader, n_passive: int) -> dict:
    values, units = joint_values(reader, "passive_target", n_passive)
    return {"passive_target": values, "passive_target_units": units}


def passive_target_of(scenario: Scenario) -> tuple[tuple, tuple] | None:
    """``(values, units)`` of ``scenario``'s passive targets (its ``[pd]`` or ``[plan]`` table,
    one per passive joint, in display units), or ``None`` when its task sets none."""
    table = scenario.pd if scenario.kind == "pd" else scenario.plan
    if "passive_target" not in table:
        return None
    return tuple(table["passive_target"]), tuple(table["passive_target_units"])


def with_passive_target(scenario: Scenario, values, units) -> Scenario:
    """``scenario`` with its passive targets replaced by ``values`` in ``units`` (display units,
    one per passive joint)."""
    key = "pd" if scenario.kind == "pd" else "plan"
    table = {**getattr(scenario, key), "passive_target": tuple(values), "passive_target_units": tuple(units)}
    return replace(scenario, **{key: table})


def _events_of(data: dict, source: str, n_joints: int) -> dict:
    """``events``, ``locked``, ``recovery`` (:mod:`fsjf.scenarios.events.event_spec`), the schedule checked."""
    events, locked, recovery = parse_events(data, source)
    if events or locked:
        check_events(events, data["passive"], locked, n_joints, float(data["duration_s"]), source)
    return {"events": events, "locked": locked, "recovery": recovery}


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario: a shipped one by name, or any ``.toml`` file by path.

    Args:
        name_or_path: a name of :func:`known_scenarios` or a ``.toml`` path (the schema of
            the module docstring; angles [deg], durations [s], base mass [kg] and inertia
            [kg m^2]).

    Returns:
        The :class:`Scenario`.

    Raises:
        UnknownScenarioError: neither a known name nor a ``.toml`` file;
        ScenarioError: malformed TOML or a bad key, naming the file and the key.
    """
    text_name = str(name_or_path)
    if text_name in known_scenarios():
        resource = scenario_dir().joinpath(f"{text_name}.toml")
        source, raw = f"{text_name}.toml", resource.read_bytes()
    else:
        path = Path(text_name)
        if not (text_name.endswith(".toml") and path.is_file()):
            raise UnknownScenarioError(text_name, known_scenarios())
        source, raw = str(path), path.read_bytes()
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"scenario {source}: not valid TOML ({exc})") from exc
    return scenario_from_dict(data, source)


def as_scenario(scenario: Scenario | str | Path) -> Scenario:
    """``scenario`` as a :class:`Scenario`: a Scenario as it is, a shipped scenario's name
    (:func:`known_scenarios`) or the path of a ``.toml`` file (:func:`load_scenario`).

    Raises:
        UnknownScenarioError: an unknown name; ScenarioError: a malformed file;
        InvalidArgumentError: another type.
    """
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, Path)):
        return load_scenario(scenario)
    raise InvalidArgumentError(
        "scenario",
        scenario,
        "a Scenario, a scenario name (" + ", ".join(known_scenarios()) + ") or a .toml path",
    )
