"""Passive joints that conserve their generalized momentum at every state, by symmetry.

The exact form's first-order relation needs every passive joint to be momentum-conserving
(DESIGN.md; :func:`fsjf.coupling.first_order.momentum_conservation` tests one state).  Some joints
are conserving at every state for a structural reason, which :func:`structurally_conserving`
recognizes from the model alone, so the batched path need not test them state by state.
"""

from __future__ import annotations

import numpy as np

from fsjf.robot.model import Robot

_AXES = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}


def _revolute_axis(joint) -> np.ndarray | None:
    """Unit axis (joint frame) of a 1-DOF revolute joint model, ``None`` for other kinds."""
    name = joint.shortname()
    if name in _AXES:
        return np.array(_AXES[name])
    if name == "JointModelRevoluteUnaligned":
        axis = np.asarray(joint.axis, float)
        return axis / np.linalg.norm(axis)
    return None


def _axisymmetric(inertia, point: np.ndarray, axis: np.ndarray, rtol: float) -> bool:
    """The body's centroid is on the line (point, axis) and its inertia is symmetric about it."""
    offset = np.asarray(inertia.lever, float) - point
    off_axis = offset - (offset @ axis) * axis
    if np.linalg.norm(off_axis) > rtol * (1.0 + np.linalg.norm(point) + np.linalg.norm(inertia.lever)):
        return False
    i_c = np.asarray(inertia.inertia, float)
    along = axis @ i_c @ axis
    alpha = 0.5 * (np.trace(i_c) - along)
    fitted = alpha * np.eye(3) + (along - alpha) * np.outer(axis, axis)
    return bool(np.linalg.norm(i_c - fitted) <= rtol * max(np.linalg.norm(i_c), 1e-300))


def structurally_conserving(robot: Robot, joint_number: int, *, rtol: float = 1e-12) -> bool:
    """True when joint ``joint_number`` conserves its generalized momentum at EVERY state by
    symmetry, so :func:`fsjf.coupling.first_order.momentum_conservation`'s residual is 0 (up to its
    finite-difference error) everywhere.

    Rotating a revolute joint leaves the free-floating arm's reduced inertia ``M*``
    unchanged when the bodies on one side of it form a single rigid body without further
    joints that is symmetric about the joint axis (centroid on the axis, inertia
    ``alpha E + beta a a^T``, both to ``rtol``):

    - the first joint, when the base body (root, with any welded or locked links) is;
      e.g. SSRMS joint 1 with an isotropic base (its axis passes through C_0);
    - the last joint, when the last body is; e.g. SSRMS joint 7.

    Otherwise ``False``: the joint must be tested state by state.
    """
    model = robot.model
    jid = model.getJointId(robot.joint_names[joint_number - 1])
    axis = _revolute_axis(model.joints[jid])
    if axis is None:
        return False
    parents = list(model.parents)
    children = [j for j in range(1, model.njoints) if parents[j] == jid]
    root_children = [j for j in range(1, model.njoints) if parents[j] == 1]
    if parents[jid] == 1 and root_children == [jid]:
        placement = model.jointPlacements[jid]
        if _axisymmetric(model.inertias[1], placement.translation, placement.rotation @ axis, rtol):
            return True
    return not children and _axisymmetric(model.inertias[jid], np.zeros(3), axis, rtol)


__all__ = ["structurally_conserving"]
