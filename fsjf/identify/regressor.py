"""The momentum regressor: total spatial momentum, linear in every body's inertial parameters.

Bodies.  ``b = 1 .. B`` with ``B = model.njoints - 1``: body 1 is the base (the free-flyer's
body, ``model.inertias[1]``), bodies 2..B the arm links in model order (a payload, when there
is one, is part of the body of the ee frame's parent joint, :func:`payload_body`).  At the
edges a body is named by its *body number*: 0 for the base, k for the link of arm joint k
(the paper's numbering; locked joints have no body of their own, their links are merged into
the parent's by ``pin.buildReducedModel``).

Parameters.  Body b, in the frame F_b of its joint (``data.oMi[b]``)::

    pi_b = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]     (10,)

(Pinocchio's ``pin.Inertia.toDynamicParameters()`` order): mass m [kg], first moment
``h = m c`` [kg m] with c the centroid in F_b, and the rotational inertia ``Ibar`` about
F_b's *origin* (not the centroid), F_b axes [kg m^2].  ``pi = [pi_1; ...; pi_B]`` (P,),
``P = 10 B``; its names and units: :func:`parameter_names`, :func:`parameter_units`.

Momentum.  With ``v_b = [nu_b; omega_b]`` the spatial velocity of F_b in F_b (``data.v[b]``
after ``pin.forwardKinematics(model, data, q, v)``) [m/s, rad/s], the body's momentum in F_b::

    h_b = I_b v_b = [m nu + omega x h;  h x nu + Ibar omega] = A(v_b) pi_b,

``A(v_b) = pin.bodyRegressor(pin.Motion.Zero(), v_b)`` (6, 10) (its ``I a + v x* I v`` with
v = 0, a = v_b).  In the world (inertial) frame, by the dual (force) action of
``oMi[b] = (R_b, p_b)``: ``[R_b f; R_b n + p_b x R_b f]`` for ``h_b = [f; n]``.  Summed::

    h(q, v) = sum_b X*_b A(v_b) pi_b = Y(q, v) pi,        Y (6, P)

with ``h = [linear momentum (N s); angular momentum about the WORLD origin (N m s)]`` in
world axes.  Pinocchio's centroidal momentum ``h_G`` has the same linear part and the angular
part about the centre of mass c_G: ``angular_origin = h_G.angular + c_G x linear``.

A free-floating system released from rest with no external force keeps ``h = 0``, so its
samples satisfy the homogeneous equations ``Y(q_k, v_k) pi = 0`` (:mod:`fsjf.identify.estimate`).
State layout: ``q = [r_0, quaternion x y z w, q_1..q_n]`` (nq,), ``v = [v_0, omega_0`` in
the LOCAL base frame``, qdot]`` (nv,) (DESIGN.md).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError, JointNumberError, ShapeError
from fsjf.identify.physical import cross_square, inertia_matrix
from fsjf.robot.model import Robot
from fsjf.robot.state import check_unit_quaternion
from fsjf.validation import as_finite_array, check_inertia, check_mass

#: The 10 parameters of one body, in ``pin.Inertia.toDynamicParameters()`` order.
COMPONENTS = ("m", "m c_x", "m c_y", "m c_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")
#: Their units: mass, first moments, second moments about the body frame origin.
COMPONENT_UNITS = ("kg", "kg m", "kg m", "kg m", *("kg m^2",) * 6)
#: 1-DOF joints whose motion subspace is constant in the joint frame (batched kinematics).
_ONE_DOF = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
}


def _split(model_or_robot) -> tuple[pin.Model, Robot | None]:
    if isinstance(model_or_robot, Robot):
        return model_or_robot.model, model_or_robot
    if isinstance(model_or_robot, pin.Model):
        return model_or_robot, None
    raise InvalidArgumentError("model", type(model_or_robot).__name__, "a pinocchio.Model or an fsjf Robot")


def body_numbers(model_or_robot) -> tuple[int, ...]:
    """The body numbers in model order: 0 (base), then the arm links' joint numbers (a Robot's
    ``joint_numbers``; for a bare ``pin.Model``, 1..B-1 in model order)."""
    model, robot = _split(model_or_robot)
    links = robot.joint_numbers if robot is not None else tuple(range(1, model.njoints - 1))
    return (0, *links)


def body_labels(model_or_robot) -> tuple[str, ...]:
    """``("base", "link 1 (joint1)", ...)``: one label per body, in model order."""
    model, _ = _split(model_or_robot)
    numbers = body_numbers(model_or_robot)
    return ("base",) + tuple(f"link {k} ({model.names[b + 1]})" for b, k in enumerate(numbers) if b)


def body_columns(model_or_robot, body: int) -> np.ndarray:
    """(10,) indices of body number ``body``'s parameters in ``pi`` (module docstring).

    Raises:
        JointNumberError: ``body`` is not a body number of the model (naming the choices).
    """
    numbers = body_numbers(model_or_robot)
    if isinstance(body, bool) or not isinstance(body, (int, np.integer)) or int(body) not in numbers:
        raise JointNumberError(
            "body", body, len(numbers) - 1, f"a body number: 0 (the base) or a link in {list(numbers[1:])}"
        )
    start = 10 * numbers.index(int(body))
    return np.arange(start, start + 10)


def payload_body(robot: Robot) -> int:
    """The body number that carries a payload at the ee: that of the ee frame's parent joint."""
    model, robot = _split(robot)
    if robot is None:
        raise InvalidArgumentError("robot", "pinocchio.Model", "an fsjf Robot (it names the ee frame)")
    return body_numbers(robot)[model.frames[robot.ee_frame_id].parentJoint - 1]


def parameter_names(model_or_robot) -> tuple[str, ...]:
    """(P,) names of the entries of ``pi``: ``"base m"``, ``"link 3 (joint3) I_xx"``, ..."""
    return tuple(f"{label} {c}" for label in body_labels(model_or_robot) for c in COMPONENTS)


def parameter_units(model_or_robot) -> tuple[str, ...]:
    """(P,) units of the entries of ``pi``: kg, kg m (first moments), kg m^2 (second moments)."""
    model, _ = _split(model_or_robot)
    return COMPONENT_UNITS * (model.njoints - 1)


def parameter_vector(model_or_robot) -> np.ndarray:
    """(P,) ``pi`` of the model's bodies (module docstring for the layout and units)."""
    model, _ = _split(model_or_robot)
    return np.concatenate([model.inertias[b].toDynamicParameters() for b in range(1, model.njoints)])


def check_parameter_vector(model_or_robot, pi, name: str = "pi") -> np.ndarray:
    """``pi`` as a finite (P,) float array for the model, else ShapeError / NonFiniteError."""
    model, _ = _split(model_or_robot)
    return as_finite_array(name, pi, (10 * (model.njoints - 1),))


def with_parameters(robot: Robot, pi, *, physical: bool = True) -> Robot:
    """A copy of ``robot`` whose bodies have the parameters ``pi`` (P,) (module docstring).

    The copy has its own model and data; ``robot`` is not changed.  ``base_mass_kg`` and
    ``base_inertia_kg_m2`` become the new base body's (as :func:`fsjf.robot.perturbation.perturb_robot`
    does) when the base's parameters change.  ``robot.recipe`` still describes the nominal robot.

    ``physical=False`` takes each body as ``pin.Inertia.FromDynamicParameters`` gives it, unchecked:
    for an estimate of the identifiable combinations only (:mod:`fsjf.scenarios.studies.identification`'s
    ``"all"``), whose split among the bodies is one of many.  The mass matrix of such a model is
    the plant's wherever the combinations are right (the momentum's null directions leave no
    trace in the joint torques), but a body may be unphysical on its own, so use it for M(q) and
    the bias forces (crba, rnea), not for the articulated-body algorithm.

    Args:
        robot: the Robot to copy.
        pi: (P,) parameters [kg, kg m, kg m^2] (module docstring's order).
        physical: check each body (default) or take it unchecked.

    Returns:
        The copy, a :class:`~fsjf.robot.model.Robot`.

    Raises:
        ShapeError, NonFiniteError: ``pi`` is not a finite (P,) array.
        InvalidMassError, InvalidInertiaError: with ``physical``, a body is not physical (mass <= 0,
            or an inertia about its centroid that is not SPD or breaks the triangle inequality), naming it.
    """
    model, robot = _split(robot)
    if robot is None:
        raise InvalidArgumentError("robot", "pinocchio.Model", "an fsjf Robot")
    pi = check_parameter_vector(robot, pi)
    new = pin.Model(model)
    for b, label in enumerate(body_labels(robot), start=1):
        p = pi[10 * (b - 1) : 10 * b]
        if not physical:
            new.inertias[b] = pin.Inertia.FromDynamicParameters(p)
            continue
        mass = check_mass(f"{label} mass", p[0])
        lever = p[1:4] / mass
        inertia = inertia_matrix(p) - mass * cross_square(lever)
        new.inertias[b] = pin.Inertia(
            mass, lever, check_inertia(f"{label} inertia about its centroid", inertia)
        )
    base_changed = not np.array_equal(pi[:10], model.inertias[1].toDynamicParameters())
    return dataclasses.replace(
        robot,
        model=new,
        data=new.createData(),
        base_mass_kg=float(new.inertias[1].mass) if base_changed else robot.base_mass_kg,
        base_inertia_kg_m2=new.inertias[1].inertia.copy() if base_changed else robot.base_inertia_kg_m2,
        notes=(*robot.notes, "inertial parameters replaced (fsjf.identify.with_parameters)"),
    )


def momentum_regressor(model_or_robot, q, v) -> np.ndarray:
    """(6, P) ``Y(q, v)`` with ``Y @ pi`` = the total spatial momentum in the world frame.

    Rows: linear momentum [N s], then angular momentum about the world origin [N m s], world
    axes.  ``q`` (nq,) with a unit base quaternion, ``v`` (nv,) (base twist in the LOCAL base
    frame).  Computed with Pinocchio, body by body (module docstring); the reference that
    :func:`stacked_regressor`'s batched route is tested against.
    """
    model, _ = _split(model_or_robot)
    q = as_finite_array("q", q, (model.nq,))
    v = as_finite_array("v", v, (model.nv,))
    check_unit_quaternion("q", q[np.newaxis])
    return _regressor_pinocchio(model, model.createData(), q, v)


def _regressor_pinocchio(model: pin.Model, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    pin.forwardKinematics(model, data, q, v)
    out = np.empty((6, 10 * (model.njoints - 1)))
    zero = pin.Motion.Zero()
    for b in range(1, model.njoints):
        out[:, 10 * (b - 1) : 10 * b] = data.oMi[b].toDualActionMatrix() @ pin.bodyRegressor(zero, data.v[b])
    return out


def stacked_regressor(model_or_robot, qs, vs) -> np.ndarray:
    """(6N, P) the regressors of N samples stacked: rows ``6k .. 6k+5`` are sample k's.

    ``qs`` (N, nq) with unit base quaternions, ``vs`` (N, nv) (base twists in the LOCAL base
    frame).  For a free-flyer root and 1-DOF revolute or prismatic joints (every fsjf robot)
    the kinematics run batched in numpy over the samples (a few ms for 1500 samples, where a
    Python loop over Pinocchio's bodies takes about 0.3 s); other models go sample by sample
    through :func:`momentum_regressor`'s Pinocchio route.

    Args:
        model_or_robot: a ``pin.Model`` or Robot.
        qs: (N, nq) configurations; vs: (N, nv) velocities [m/s, rad/s].

    Returns:
        (6N, P) the stacked regressor [momentum units per parameter unit].

    Raises:
        ShapeError, NonFiniteError: bad ``qs`` / ``vs`` (N differs, wrong width, NaN).
        InvalidArgumentError: a base quaternion that is not unit, naming the sample.
    """
    model, _ = _split(model_or_robot)
    qs = as_finite_array("qs", qs, (-1, model.nq))
    vs = as_finite_array("vs", vs, (-1, model.nv))
    if len(vs) != len(qs):
        raise ShapeError("vs", vs.shape, f"({len(qs)}, {model.nv}), one row per row of qs")
    if len(qs) == 0:
        raise ShapeError("qs", qs.shape, f"(N, {model.nq}) with N >= 1")
    check_unit_quaternion("qs", qs)
    axes = _joint_axes(model)
    if axes is None:
        data = model.createData()
        return np.vstack([_regressor_pinocchio(model, data, q, v) for q, v in zip(qs, vs, strict=True)])
    rot, pos, vel = _batched_kinematics(model, axes, qs, vs)
    return _assemble(rot, pos, vel).reshape(6 * len(qs), -1)


def _joint_axes(model: pin.Model) -> list[np.ndarray] | None:
    """Each joint's constant motion subspace S (6,) (index 0: unused, 1: the free-flyer), or
    ``None`` when the model has a joint the batched route does not handle."""
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        return None
    for j in range(2, model.njoints):
        if model.joints[j].shortname() not in _ONE_DOF or model.parents[j] == 0:
            return None
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    axes = [np.zeros(6), np.zeros(6)]
    for j in range(2, model.njoints):
        axes.append(pin.getJointJacobian(model, data, j, pin.LOCAL)[:, model.joints[j].idx_v].copy())
    return axes


def _skew(x: np.ndarray) -> np.ndarray:
    """(..., 3, 3) the cross-product matrices of ``x`` (..., 3)."""
    out = np.zeros((*x.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -x[..., 2], x[..., 1], -x[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = x[..., 2], -x[..., 1], x[..., 0]
    return out


def _quaternion_matrix(quat: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations of unit quaternions (N, 4) x y z w (Eigen's formula)."""
    x, y, z, w = quat.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def _batched_kinematics(model: pin.Model, axes, qs: np.ndarray, vs: np.ndarray):
    """World placements ``(R (N, B, 3, 3), p (N, B, 3))`` of the joint frames and their local
    spatial velocities ``(N, B, 6)`` [m/s, rad/s], as ``pin.forwardKinematics`` gives them."""
    n, bodies = len(qs), model.njoints - 1
    rot, pos, vel = np.empty((n, bodies, 3, 3)), np.empty((n, bodies, 3)), np.empty((n, bodies, 6))
    root = model.jointPlacements[1]
    rot[:, 0] = root.rotation @ _quaternion_matrix(qs[:, 3:7])
    pos[:, 0] = root.translation + qs[:, 0:3] @ root.rotation.T
    vel[:, 0] = vs[:, 0:6]
    for j in range(2, model.njoints):
        joint, s = model.joints[j], axes[j]
        angle, rate = qs[:, joint.idx_q], vs[:, joint.idx_v]
        placement = model.jointPlacements[j]
        if np.any(s[3:]):  # revolute about s[3:] (Rodrigues), through the joint frame origin
            k = _skew(s[3:])
            turn = np.eye(3) + np.sin(angle)[:, None, None] * k + (1 - np.cos(angle))[:, None, None] * (k @ k)
            shift = np.zeros((n, 3))
        else:  # prismatic along s[:3]
            turn = np.broadcast_to(np.eye(3), (n, 3, 3))
            shift = angle[:, None] * s[:3]
        r_rel = placement.rotation @ turn  # parent frame <- this joint's frame
        p_rel = placement.translation + shift @ placement.rotation.T
        parent = model.parents[j] - 1
        rot[:, j - 1] = rot[:, parent] @ r_rel
        pos[:, j - 1] = pos[:, parent] + np.einsum("nij,nj->ni", rot[:, parent], p_rel)
        nu, omega = vel[:, parent, :3], vel[:, parent, 3:]
        rel_t = np.swapaxes(r_rel, -1, -2)
        vel[:, j - 1, :3] = np.einsum("nij,nj->ni", rel_t, nu - np.cross(p_rel, omega))
        vel[:, j - 1, 3:] = np.einsum("nij,nj->ni", rel_t, omega)
        vel[:, j - 1] += rate[:, None] * s
    return rot, pos, vel


def _assemble(rot: np.ndarray, pos: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """(N, 6, B * 10) world momentum regressors from the batched kinematics (module docstring)."""
    n, bodies = vel.shape[:2]
    nu, omega = vel[..., :3], vel[..., 3:]
    local = np.zeros((n, bodies, 6, 10))  # A(v_b) = pin.bodyRegressor(0, v_b)
    local[..., 0:3, 0] = nu
    local[..., 0:3, 1:4] = _skew(omega)
    local[..., 3:6, 1:4] = -_skew(nu)
    wx, wy, wz = omega[..., 0], omega[..., 1], omega[..., 2]
    local[..., 3, 4], local[..., 3, 5], local[..., 3, 7] = wx, wy, wz
    local[..., 4, 5], local[..., 4, 6], local[..., 4, 8] = wx, wy, wz
    local[..., 5, 7], local[..., 5, 8], local[..., 5, 9] = wx, wy, wz
    linear = rot @ local[..., 0:3, :]
    angular = rot @ local[..., 3:6, :] + _skew(pos) @ linear
    out = np.concatenate([linear, angular], axis=-2)  # (N, B, 6, 10)
    return np.ascontiguousarray(out.transpose(0, 2, 1, 3)).reshape(n, 6, bodies * 10)


__all__ = [
    "COMPONENTS",
    "COMPONENT_UNITS",
    "body_columns",
    "body_labels",
    "body_numbers",
    "check_parameter_vector",
    "momentum_regressor",
    "parameter_names",
    "parameter_units",
    "parameter_vector",
    "payload_body",
    "stacked_regressor",
    "with_parameters",
]
