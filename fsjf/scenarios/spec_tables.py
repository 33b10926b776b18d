"""The typed TOML reader of :mod:`fsjf.scenarios.spec` and its planner tables ``[ocp]``
and ``[task_pd]`` (only the keys given are returned; defaults live with their planner)."""

from __future__ import annotations

import math
from typing import Any

from fsjf.errors import ScenarioError
from fsjf.motion.ocp_spec import HARD_STARTS, INTEGRATORS, OcpWeights

WARM_STARTS = ("rest", "first-order")
#: The weights ``[ocp.weights]`` may set: the fields of :class:`fsjf.motion.ocp_spec.OcpWeights`.
OCP_WEIGHTS = tuple(OcpWeights.__dataclass_fields__)
#: ``[task_pd]`` keys (fsjf.motion.task_pd.TaskPD's settings).
TASK_PD_KEYS = (
    "kp", "kd", "weights", "damping", "singular_threshold", "max_damping", "null_space_damping",
    "posture_gain", "limit_gain", "metric",
)  # fmt: skip
#: Row blocks a ``[task_pd]`` gain table may name (fsjf.motion.task_pd.TASK_BLOCKS and alias).
TASK_PD_BLOCKS = ("ee_linear", "ee_angular", "passive", "base_angular", "base_attitude")


#: How a wanted type is said in a message, in TOML's words (never "<class 'int'>").
TYPE_WORDS = {
    bool: "true or false",
    int: "a whole number",
    float: "a number",
    (int, float): "a number",
    str: "a string",
    list: "a list",
    dict: "a table",
    object: "a value",
}


def say_type(kind: type | tuple) -> str:
    """``kind`` in words: ``(int, float)`` -> ``"a number"``, ``bool`` -> ``"true or false"``."""
    if kind in TYPE_WORDS:
        return TYPE_WORDS[kind]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join(TYPE_WORDS.get(k, f"a {k.__name__}") for k in kinds)


class _Reader:
    """Typed access to a TOML table that names the file and key on every error."""

    def __init__(self, data: dict, source: str, prefix: str = ""):
        self.data, self.source, self.prefix = data, source, prefix

    def fail(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(f"scenario {self.source}: key {self.prefix + key!r}: {reason}")

    def get(
        self, key: str, default: Any = ..., *, kind: type | tuple = object, what: str | None = None
    ) -> Any:
        """``data[key]`` (``default`` when absent; ``...``: required) of type ``kind``; a wrong
        type is refused with ``what`` (default: :func:`say_type` of ``kind``)."""
        if key not in self.data:
            if default is ...:
                raise self.fail(key, "missing")
            return default
        value = self.data[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
            raise self.fail(key, f"expected {what or say_type(kind)}, got {value!r}")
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
        value = self.get(key, default, kind=list, what="a list of numbers")
        if value is None:
            return None
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
            raise self.fail(key, f"expected a list of numbers, got {value!r}")
        if not all(math.isfinite(x) for x in value):
            raise self.fail(key, f"expected finite numbers (no nan or inf), got {value!r}")
        if length is not None and len(value) != length:
            raise self.fail(key, f"expected {length} numbers, got {len(value)}")
        if not all(math.isfinite(x) for x in value):
            raise self.fail(key, f"expected finite numbers, got {value!r}")
        return tuple(float(x) for x in value)

    def choice(self, key: str, choices: tuple[str, ...], default: Any = ...) -> str:
        value = self.get(key, default, kind=str)
        if value not in choices:
            raise self.fail(key, f"{value!r} is not one of {', '.join(choices)}")
        return value

    def table(self, key: str, required: bool = False) -> _Reader:
        value = self.get(key, ... if required else {}, kind=dict, what=f"a table [{self.prefix}{key}]")
        return _Reader(value, self.source, f"{self.prefix}{key}.")


def ocp_table(top: _Reader) -> dict:
    """The validated ``[ocp]`` table (only the keys given)."""
    ocp = top.table("ocp")
    out: dict = {}
    for key in ("knots", "max_iterations", "fine_knots"):
        if key in ocp.data:
            value = ocp.get(key, kind=int, what="a whole number >= 1")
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
    if "hard_start" in ocp.data:
        out["hard_start"] = ocp.choice("hard_start", HARD_STARTS)
    for key in ("refine", "hard_constraints"):
        if key in ocp.data:
            out[key] = ocp.get(key, kind=bool)
    if "weights" in ocp.data:
        weights = ocp.table("weights")
        for key in weights.data:
            if key not in OCP_WEIGHTS:
                raise weights.fail(key, f"unknown; allowed: {', '.join(OCP_WEIGHTS)}")
        out["weights"] = {key: weights.number(key, non_negative=True) for key in weights.data}
    return out


def task_pd_table(top: _Reader) -> dict:
    """The validated ``[task_pd]`` table (only the keys given)."""
    table = top.table("task_pd")
    out: dict = {}
    for key in ("kp", "kd", "weights"):
        if key not in table.data:
            continue
        if isinstance(table.data[key], dict):
            blocks = table.table(key)
            for block in blocks.data:
                if block not in TASK_PD_BLOCKS:
                    raise blocks.fail(block, f"unknown row block; allowed: {', '.join(TASK_PD_BLOCKS)}")
            out[key] = {
                b: blocks.number(b, positive=key == "weights", non_negative=True) for b in blocks.data
            }
        else:
            out[key] = table.number(key, positive=key == "weights", non_negative=True)
    for key in ("damping", "max_damping", "null_space_damping", "posture_gain", "limit_gain"):
        if key in table.data:
            out[key] = table.number(key, non_negative=True)
    if "singular_threshold" in table.data:
        out["singular_threshold"] = table.number("singular_threshold", positive=True)
    if "metric" in table.data:
        out["metric"] = table.choice("metric", ("acceleration", "inertia"))
    return out
