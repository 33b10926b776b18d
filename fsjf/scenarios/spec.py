"""The paper's Section 5 task scenarios as data (one TOML file each) and their loader.

Schema (every scenario)::

    name, title, section          strings
    kind = "plan" | "pd"          first-order plan + physics replay, or second-order PD
    duration_s                    > 0 [s]
    passive = [j, ...]            free-swinging joints (1-based)
    q0_deg = [...]                initial joint angles [deg], one per arm joint
    base_pose = [x, y, z, roll, pitch, yaw]   [m, deg], optional (default zeros)
    [base] mass_kg, inertia_diag_kg_m2        optional override of the URDF's base

    [plan]  (kind = "plan")       task (see TASKS), rows (eq 42 row names), profile
                                  ("quartic" | "quintic"), feedback_gain [1/s], steps,
                                  and per task: passive_target_deg, path ("arc"|"line"),
                                  ee_target_m, ee_mid_m, ee_target_rpy_deg; damping
                                  (damped least squares, default 0)
    [fallback] kp, kd, null_space_damping   (optional) PD gains of the second-order
                                  fallback, and eq 78's zeta = -c thetadot_A
    [ocp]   (optional)            the optimal-control planner's settings: knots or
                                  knot_interval_s [s], integrator ("rk4" | "euler"),
                                  tau_max_Nm, velocity_bound_rad_s, position_bound_deg,
                                  max_iterations, max_wall_s, warm_start ("rest" |
                                  "first-order"), and [ocp.weights] (OcpWeights)
    [pd]    (kind = "pd")         passive_target_deg, kp [1/s^2], kd [1/s], settle_band_deg,
                                  null_space_damping (eq 78's zeta = -c thetadot_A; default 0,
                                  eq 82 as printed)

Errors name the file and the key (:class:`~fsjf.errors.ScenarioError`).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from fsjf.errors import ScenarioError, UnknownScenarioError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

KINDS = ("plan", "pd")
TASKS = ("track-ee", "regulate-passive", "track-ee-and-regulate", "regulate-fixed-attitude")
PROFILES = ("quartic", "quintic")
PATHS = ("arc", "line")
INTEGRATORS = ("rk4", "euler")
WARM_STARTS = ("rest", "first-order")
#: The weights ``[ocp.weights]`` may set (the fields of fsjf.motion.ocp.OcpWeights).
OCP_WEIGHTS = (
    "control", "velocity", "ee_path", "ee_final", "passive_final", "rest_final", "limits", "base_attitude",
)  # fmt: skip


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see the module docstring for the fields' meaning and units)."""

    name: str
    title: str
    section: str
    kind: str
    duration_s: float
    passive: tuple[int, ...]
    q0_deg: tuple[float, ...]
    base_pose: tuple[float, ...] = (0.0,) * 6
    base_mass_kg: float | None = None
    base_inertia_diag_kg_m2: tuple[float, ...] | None = None
    plan: dict = field(default_factory=dict)
    fallback: dict = field(default_factory=dict)
    pd: dict = field(default_factory=dict)
    source: str = ""
    ocp: dict = field(default_factory=dict)


def scenario_dir():
    """The folder (an importlib resource) that holds the shipped scenario TOML files."""
    return resources.files("fsjf.scenarios")


def known_scenarios() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.name[: -len(".toml")] for p in scenario_dir().iterdir() if p.name.endswith(".toml"))


class _Reader:
    """Typed access to a TOML table that names the file and key on every error."""

    def __init__(self, data: dict, source: str, prefix: str = ""):
        self.data, self.source, self.prefix = data, source, prefix

    def fail(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(f"scenario {self.source}: key {self.prefix + key!r}: {reason}")

    def get(self, key: str, default: Any = ..., *, kind: type | tuple = object) -> Any:
        if key not in self.data:
            if default is ...:
                raise self.fail(key, "missing")
            return default
        value = self.data[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
            raise self.fail(key, f"expected {getattr(kind, '__name__', kind)}, got {value!r}")
        return value

    def number(self, key: str, default: Any = ..., *, positive: bool = False, non_negative: bool = False):
        value = self.get(key, default, kind=(int, float))
        if value is None:
            return None
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(key, f"expected a finite number, got {value!r}")
        if positive and not value > 0:
            raise self.fail(key, f"expected a number > 0, got {value!r}")
        if non_negative and value < 0:
            raise self.fail(key, f"expected a number >= 0, got {value!r}")
        return value

    def numbers(self, key: str, default: Any = ..., *, length: int | None = None) -> tuple | None:
        value = self.get(key, default, kind=list)
        if value is None:
            return None
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
            raise self.fail(key, f"expected a list of numbers, got {value!r}")
        if not all(math.isfinite(x) for x in value):
            raise self.fail(key, f"expected finite numbers (no nan or inf), got {value!r}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"expected {length} numbers, got {len(value)}")
        return tuple(float(x) for x in value)

    def choice(self, key: str, choices: tuple[str, ...], default: Any = ...) -> str:
        value = self.get(key, default, kind=str)
        if value not in choices:
            raise self.fail(key, f"{value!r} is not one of {', '.join(choices)}")
        return value

    def table(self, key: str, required: bool = False) -> _Reader:
        value = self.get(key, ... if required else {}, kind=dict)
        return _Reader(value, self.source, f"{self.prefix}{key}.")


def _check_joint_list(reader: _Reader, key: str) -> tuple[int, ...]:
    value = reader.get(key, kind=list)
    if not value or not all(isinstance(j, int) and not isinstance(j, bool) and j >= 1 for j in value):
        raise reader.fail(key, f"expected a non-empty list of joint numbers >= 1, got {value!r}")
    return tuple(value)


#: The keys each table may hold; any other key is a typo and is refused by name.
ALLOWED_KEYS = {
    "": {
        "name",
        "title",
        "section",
        "kind",
        "duration_s",
        "passive",
        "q0_deg",
        "base_pose",
        "base",
        "plan",
        "fallback",
        "pd",
        "ocp",
    },
    "base": {"mass_kg", "inertia_diag_kg_m2"},
    "plan": {
        "task",
        "rows",
        "profile",
        "feedback_gain",
        "steps",
        "damping",
        "passive_target_deg",
        "path",
        "ee_target_m",
        "ee_mid_m",
        "ee_target_rpy_deg",
    },
    "fallback": {"kp", "kd", "null_space_damping"},
    "pd": {"passive_target_deg", "kp", "kd", "settle_band_deg", "null_space_damping"},
    "ocp": {
        "knots",
        "knot_interval_s",
        "integrator",
        "tau_max_Nm",
        "velocity_bound_rad_s",
        "position_bound_deg",
        "max_iterations",
        "max_wall_s",
        "warm_start",
        "weights",
    },
}


def _ocp_table(top: _Reader) -> dict:
    """The validated ``[ocp]`` table (only the keys given)."""
    ocp = top.table("ocp")
    out: dict = {}
    for key in ("knots", "max_iterations"):
        if key in ocp.data:
            value = ocp.get(key, kind=int)
            if value < 1:
                raise ocp.fail(key, f"expected a whole number >= 1, got {value!r}")
            out[key] = value
    for key in ("knot_interval_s", "tau_max_Nm", "velocity_bound_rad_s", "position_bound_deg", "max_wall_s"):
        if key in ocp.data:
            out[key] = ocp.number(key, positive=True)
    if "integrator" in ocp.data:
        out["integrator"] = ocp.choice("integrator", INTEGRATORS)
    if "warm_start" in ocp.data:
        out["warm_start"] = ocp.choice("warm_start", WARM_STARTS)
    if "weights" in ocp.data:
        weights = ocp.table("weights")
        for key in weights.data:
            if key not in OCP_WEIGHTS:
                raise weights.fail(key, f"unknown; allowed: {', '.join(OCP_WEIGHTS)}")
        out["weights"] = {key: weights.number(key, non_negative=True) for key in weights.data}
    return out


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
        }
        if task != "track-ee":
            plan_table["passive_target_deg"] = plan.numbers("passive_target_deg", length=len(passive))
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
            "passive_target_deg": pd.numbers("passive_target_deg", length=len(passive)),
            "kp": pd.number("kp", non_negative=True),
            "kd": pd.number("kd", non_negative=True),
            "settle_band_deg": pd.number("settle_band_deg", 0.1, positive=True),
            "null_space_damping": pd.number("null_space_damping", 0.0, non_negative=True),
        }
    return Scenario(
        name=top.get("name", kind=str),
        title=top.get("title", "", kind=str),
        section=top.get("section", "", kind=str),
        kind=kind,
        duration_s=top.number("duration_s", positive=True),
        passive=passive,
        q0_deg=top.numbers("q0_deg"),
        base_pose=top.numbers("base_pose", [0.0] * 6, length=6),
        base_mass_kg=base.number("mass_kg", None, positive=True),
        base_inertia_diag_kg_m2=base.numbers("inertia_diag_kg_m2", None, length=3),
        plan=plan_table,
        fallback=fallback_table,
        pd=pd_table,
        source=source,
        ocp=_ocp_table(top),
    )


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A shipped scenario by name, or any scenario file by path (``.toml``)."""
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
