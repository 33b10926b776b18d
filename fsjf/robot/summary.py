"""A model summary as plain data (JSON-ready), for ``fsjf info`` and the demo."""

from __future__ import annotations

import hashlib
import math
from functools import lru_cache
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from fsjf.robot.joint_units import joint_units
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation


def ee_pose_world(robot: Robot, q: np.ndarray) -> pin.SE3:
    """Pose of the ``ee`` frame in the inertial frame at configuration ``q`` (nq,)."""
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return robot.data.oMf[robot.ee_frame_id].copy()


def model_summary(robot: Robot, q: np.ndarray, arm_values_si: np.ndarray) -> dict:
    """Masses [kg], sizes, joint table (with DH rows and limits), base and ee pose at ``q``.

    Each joint's ``limits``: position [deg], velocity [deg/s and rad/s], effort [N m], each
    ``None`` when unbounded (:meth:`fsjf.robot.limits.JointLimits.to_dict`); ``None`` for a
    locked joint.

    ``arm_values_si`` (n_joints,) [rad | m] are the full arm's joint values that ``q`` was
    built from (locked joints included, at their locked angles); each joint's ``q`` is shown
    in its ``q_unit`` (deg for a revolute joint, m for a prismatic one).
    """
    model = robot.model
    limits = {entry["number"]: entry for entry in robot.limits.to_dict()}
    joints = []
    for number in range(1, robot.n_joints + 1):
        entry: dict = {"number": number, "name": robot.joint_names[number - 1]}
        if number in robot.locked:
            entry["locked_at_deg"] = math.degrees(robot.locked[number])
        units = joint_units(robot, number)
        value = robot.locked[number] if number in robot.locked else float(arm_values_si[number - 1])
        entry["q"], entry["q_unit"] = units.to_display(value), units.position
        if robot.dh is not None:
            row = robot.dh.rows[number - 1]
            entry["dh"] = {
                "alpha_prev_deg": round(math.degrees(row.alpha_prev_rad), 12),
                "a_prev_m": row.a_prev_m,
                "theta_offset_deg": round(math.degrees(row.theta_offset_rad), 12),
                "d_m": row.d_m,
            }
            entry["mass_kg"] = row.mass_kg
        else:
            jid = model.getJointId(robot.joint_names[number - 1]) if number not in robot.locked else 0
            entry["mass_kg"] = float(model.inertias[jid].mass) if jid else float("nan")
        # locked joints are rigid: no limits; unbounded limits are None
        entry["limits"] = {
            k: v for k, v in limits.get(number, {}).items() if k not in ("number", "name")
        } or None
        joints.append(entry)
    link_masses = [j["mass_kg"] for j in joints]
    pose = ee_pose_world(robot, q)
    return {
        "robot": robot.name or robot.source,
        "source": robot.source,
        "nq": model.nq,
        "nv": model.nv,
        "gravity": model.gravity.linear.tolist(),
        "base": {
            "mass_kg": robot.base_mass_kg,
            "inertia_kg_m2": np.asarray(robot.base_inertia_kg_m2).tolist(),
            "position_m": q[:3].tolist(),
            "rpy_deg": np.degrees(pin.rpy.matrixToRpy(base_rotation(q))).tolist(),
        },
        "link_masses_kg": link_masses,
        "total_mass_kg": robot.total_mass_kg(),
        "locked": {str(k): math.degrees(v) for k, v in robot.locked.items()},
        "notes": list(robot.notes),
        "joints": joints,
        "ee": {
            "frame": robot.ee_frame,
            "position_m": pose.translation.tolist(),
            "rpy_deg": np.degrees(pin.rpy.matrixToRpy(pose.rotation)).tolist(),
        },
    }


def fsjf_version() -> str:
    """The installed fsjf version (``"unknown"`` when run from a source tree not installed)."""
    try:
        return metadata.version("fsjf")
    except metadata.PackageNotFoundError:  # pragma: no cover - not installed
        return "unknown"


@lru_cache(maxsize=32)
def _sha256(path: str, mtime_ns: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def robot_identity(robot: Robot) -> dict:
    """Which robot a report is about, JSON-ready: ``name``, ``urdf`` (path) and ``urdf_sha256``
    (digest of the file's bytes), ``base_mass_kg`` [kg], ``base_inertia_kg_m2`` (3x3, about
    C_0, base axes) [kg m^2], ``ee_frame``, ``joint_names``, ``locked_deg`` ({joint number:
    angle [deg]})."""
    path = Path(robot.source)
    try:
        digest = _sha256(str(path.resolve()), path.stat().st_mtime_ns)
    except OSError:
        digest = None
    return {
        "name": robot.name,
        "urdf": str(path),
        "urdf_sha256": digest,
        "base_mass_kg": float(robot.base_mass_kg),
        "base_inertia_kg_m2": np.asarray(robot.base_inertia_kg_m2, float).tolist(),
        "ee_frame": robot.ee_frame,
        "joint_names": list(robot.joint_names),
        "locked_deg": {str(k): math.degrees(a) for k, a in robot.locked.items()},
    }
