"""Serial arms described by a modified (Craig) DH table plus link inertias.

Convention (DESIGN.md): ``T(i-1 -> i) = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i + q_i)
TransZ(d_i)``, with ``theta_i`` a constant offset and ``q_i`` the joint variable [rad].
DH frame 0 is the base frame (for the paper's arm, the base centroid frame Sigma_0).

This module holds the data (:class:`DHRobot`), reads it from a TOML table and computes
the DH transforms with numpy.  It knows nothing of any particular arm.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fsjf.errors import RobotFileError
from fsjf.robot.limits import check_joint_limit
from fsjf.validation import as_finite_array, check_inertia, check_mass

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


@dataclass(frozen=True)
class DHRow:
    """One joint of a modified-DH chain and the link it moves.

    Attributes:
        number: joint number, 1-based along the chain.
        alpha_prev_rad: twist alpha_{i-1} [rad].
        a_prev_m: link length a_{i-1} [m].
        theta_offset_rad: constant joint-angle offset theta_i [rad].
        d_m: link offset d_i [m].
        mass_kg: link mass m_i [kg].
        inertia_kg_m2: (3, 3) inertia about the link centroid, in frame-i axes [kg m^2].
        centroid_m: (3,) link centroid P_cii in frame i [m].
        position_limit_rad: (lower, upper) of q_i [rad]; default Section 5.2.1's [-180, 180] deg.
        velocity_limit_rad_s: largest |qdot_i| [rad/s] (``inf``: unbounded, the default).
        effort_limit_Nm: largest |tau_i| [N m] (``inf``: unbounded, the default).
    """

    number: int
    alpha_prev_rad: float
    a_prev_m: float
    theta_offset_rad: float
    d_m: float
    mass_kg: float
    inertia_kg_m2: np.ndarray
    centroid_m: np.ndarray
    position_limit_rad: tuple[float, float] = (-math.pi, math.pi)
    velocity_limit_rad_s: float = math.inf
    effort_limit_Nm: float = math.inf


#: Position range of a joint whose table row gives none [deg] (the paper's, Section 5.2.1).
DEFAULT_POSITION_LIMIT_DEG = (-180.0, 180.0)


@dataclass(frozen=True)
class DHRobot:
    """A DH arm on a base.

    Attributes:
        name: robot name (used for the URDF robot name).
        rows: the joints in chain order.
        base_mass_kg: m_0 [kg].
        base_inertia_kg_m2: (3, 3) I_0 about the base centroid C_0, base axes [kg m^2].
        base_centroid_m: (3,) C_0 in DH frame 0 [m] (zero for the paper's arm).
        ee_frame: name of the end-effector frame.
        ee_offset_m: (3,) origin of the end-effector frame in the last DH frame [m].
        visual: sizes of the primitive visual geometry [m].
    """

    name: str
    rows: tuple[DHRow, ...]
    base_mass_kg: float
    base_inertia_kg_m2: np.ndarray
    base_centroid_m: np.ndarray
    ee_frame: str = "ee"
    ee_offset_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    visual: dict[str, Any] = field(default_factory=dict)

    @property
    def n_joints(self) -> int:
        return len(self.rows)


def rot_x(angle_rad: float) -> np.ndarray:
    """(3, 3) rotation about x by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle_rad: float) -> np.ndarray:
    """(3, 3) rotation about z by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def dh_fixed_transform(row: DHRow) -> np.ndarray:
    """(4, 4) ``RotX(alpha) TransX(a) RotZ(theta) TransZ(d)``: joint i's frame at q_i = 0.

    Since RotZ(q) commutes with TransZ(d), the full ``T(i-1 -> i)`` is this matrix
    times ``RotZ(q_i)``; that is why a URDF revolute joint about z reproduces it.
    """
    t = np.eye(4)
    t[:3, :3] = rot_x(row.alpha_prev_rad) @ rot_z(row.theta_offset_rad)
    t[:3, 3] = [
        row.a_prev_m,
        -math.sin(row.alpha_prev_rad) * row.d_m,
        math.cos(row.alpha_prev_rad) * row.d_m,
    ]
    return t


def _table_error(path: Any, key: str, reason: str) -> RobotFileError:
    return RobotFileError(path, f"key {key!r}: {reason}")


def _get(table: dict, key: str, path: Any, where: str) -> Any:
    if key not in table:
        raise _table_error(path, f"{where}{key}", "missing")
    return table[key]


def dh_robot_from_dict(data: dict, source: Any = "<dict>") -> DHRobot:
    """Build and validate a :class:`DHRobot` from the TOML schema of ``robots/ssrms.toml``."""
    try:
        base = _get(data, "base", source, "")
        rows = []
        for k, raw in enumerate(_get(data, "joint", source, "")):
            where = f"joint[{k}]."
            number = int(_get(raw, "number", source, where))
            if number != k + 1:
                raise _table_error(source, f"{where}number", f"{number} out of order, expected {k + 1}")
            rows.append(
                DHRow(
                    number=number,
                    alpha_prev_rad=math.radians(float(_get(raw, "alpha_prev_deg", source, where))),
                    a_prev_m=float(_get(raw, "a_prev_m", source, where)),
                    theta_offset_rad=math.radians(float(_get(raw, "theta_offset_deg", source, where))),
                    d_m=float(_get(raw, "d_m", source, where)),
                    mass_kg=check_mass(f"{where}mass_kg", _get(raw, "mass_kg", source, where)),
                    inertia_kg_m2=check_inertia(
                        f"{where}inertia_diag_kg_m2",
                        _get(raw, "inertia_diag_kg_m2", source, where),
                    ),
                    centroid_m=as_finite_array(
                        f"{where}centroid_m", _get(raw, "centroid_m", source, where), (3,)
                    ),
                    **_row_limits(raw, f"joint {number}"),
                )
            )
        if not rows:
            raise _table_error(source, "joint", "the table has no joints")
        ee = data.get("ee", {})
        return DHRobot(
            name=str(data.get("name", "robot")),
            rows=tuple(rows),
            base_mass_kg=check_mass("base.mass_kg", _get(base, "mass_kg", source, "base.")),
            base_inertia_kg_m2=check_inertia(
                "base.inertia_diag_kg_m2", _get(base, "inertia_diag_kg_m2", source, "base.")
            ),
            base_centroid_m=as_finite_array("base.centroid_m", base.get("centroid_m", [0.0, 0.0, 0.0]), (3,)),
            ee_frame=str(ee.get("frame", "ee")),
            ee_offset_m=as_finite_array("ee.offset_m", ee.get("offset_m", [0.0, 0.0, 0.0]), (3,)),
            visual={**data.get("visual", {}), "base_box_m": base.get("visual_box_m", [1, 1, 1])},
        )
    except (TypeError, AttributeError) as exc:
        raise RobotFileError(source, f"malformed table: {exc}") from exc


def _row_limits(raw: dict, where: str) -> dict:
    """The optional limits of one table row: ``position_limit_deg = [min, max]``,
    ``velocity_limit_deg_s`` and ``effort_limit_Nm`` (absent: Section 5.2.1's range,
    unbounded velocity and effort)."""
    lower_deg, upper_deg = as_finite_array(
        f"{where} position_limit_deg", raw.get("position_limit_deg", DEFAULT_POSITION_LIMIT_DEG), (2,)
    )
    velocity = math.radians(float(raw.get("velocity_limit_deg_s", math.inf)))
    effort = float(raw.get("effort_limit_Nm", math.inf))
    lower, upper = math.radians(lower_deg), math.radians(upper_deg)
    check_joint_limit(where, lower, upper, velocity, effort)
    return {"position_limit_rad": (lower, upper), "velocity_limit_rad_s": velocity, "effort_limit_Nm": effort}


def load_dh_table(path: str | Path) -> DHRobot:
    """Read a DH parameter table (TOML, schema of ``robots/ssrms.toml``)."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError as exc:
        raise RobotFileError(path, "no such file") from exc
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise RobotFileError(path, str(exc)) from exc
    return dh_robot_from_dict(data, path)
