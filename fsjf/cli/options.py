"""Options shared by the CLI subcommands, and their conversion to fsjf objects.

Values are parsed here, not by argparse ``type=`` callables, so that every bad value
raises an :class:`fsjf.errors.FsjfError` naming the option (exit status 2).
Where a subcommand does hand argparse a single number, :func:`number_arg` and
:func:`whole_number_arg` say a bad one in words ("expected a number, got 'abc'").
Angles are in degrees at this edge, radians inside.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.fileio import OutputKind, check_output_directory
from fsjf.robot.base import BASE_PRESETS, resolve_base
from fsjf.robot.joint_units import joint_units, joint_values_si, parse_joint_value
from fsjf.robot.model import Robot, load_robot
from fsjf.robot.state import make_configuration

#: The configuration quoted throughout Section 5 of the paper [deg].
PAPER_Q_DEG = (-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0)


def number_arg(text: str) -> float:
    """argparse ``type=`` for one number: refused as "expected a number", not argparse's
    "invalid float value" (range checks are the caller's)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def add_observer_options(parser: argparse.ArgumentParser) -> None:
    """``--noise-deg``, ``--noise-deg-s``, ``--mass-uncertainty``, ``--gain`` and
    ``--smoothing``: the sensor noise, model error, gain and smoothing pole of the momentum
    observer (``fsjf detect``, ``fsjf fdi``);
    :func:`observer_options` checks them."""
    parser.add_argument(
        "--noise-deg",
        type=number_arg,
        default=0.0,
        metavar="S",
        help="joint-angle noise std [deg] (default 0)",
    )
    parser.add_argument(
        "--noise-deg-s", type=number_arg, default=0.0, metavar="S",
        help="noise std [deg/s] on the joint rates and the base angular rates (default 0)",
    )  # fmt: skip
    parser.add_argument(
        "--mass-uncertainty", type=number_arg, default=0.0, metavar="U",
        help="the observer's model: link masses, inertias and centroids off by up to U (relative, "
        "in [0, 1), seeded; default 0)",
    )  # fmt: skip
    parser.add_argument(
        "--gain", type=number_arg, default=5.0, metavar="K", help="observer gain K_O [1/s] (default 5)"
    )
    parser.add_argument(
        "--smoothing", type=number_arg, default=5.0, metavar="K",
        help="second pole K_S [1/s] of the smoothed residual, a second detection channel that "
        "stands rate noise (default 5; 0: the raw residual only)",
    )  # fmt: skip


def observer_options(args: argparse.Namespace) -> dict:
    """``{noise_deg, noise_deg_s, mass_uncertainty, gain_per_s, smoothing_per_s}`` of :func:`add_observer_options`,
    each checked (InvalidArgumentError naming the option and what is allowed)."""
    checks = (
        ("--noise-deg", "noise_deg", args.noise_deg, lambda x: x >= 0.0, "a std >= 0 deg"),
        ("--noise-deg-s", "noise_deg_s", args.noise_deg_s, lambda x: x >= 0.0, "a std >= 0 deg/s"),
        ("--mass-uncertainty", "mass_uncertainty", args.mass_uncertainty, lambda x: 0.0 <= x < 1.0,
         "a relative bound in [0, 1)"),
        ("--gain", "gain_per_s", args.gain, lambda x: x > 0.0, "a gain > 0 1/s"),
        ("--smoothing", "smoothing_per_s", args.smoothing, lambda x: x >= 0.0,
         "a pole >= 0 1/s (0: the raw residual only)"),
    )  # fmt: skip
    for option, _, value, ok, allowed in checks:
        if not (math.isfinite(value) and ok(value)):
            raise InvalidArgumentError(option, value, allowed)
    return {key: float(value) for _, key, value, _, _ in checks}


def whole_number_arg(text: str) -> int:
    """argparse ``type=`` for one whole number: refused as "expected a whole number", not
    argparse's "invalid int value" (range checks are the caller's)."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def parse_floats(option: str, text: str | None, count: int | tuple[int, ...] | None = None):
    """Comma-separated floats; ``count`` is the allowed number (or numbers) of values."""
    if text is None:
        return None
    try:
        values = [float(x) for x in str(text).replace(" ", "").split(",") if x != ""]
    except ValueError as exc:
        raise InvalidArgumentError(option, text, "comma-separated numbers") from exc
    counts = (count,) if isinstance(count, int) else count
    if counts is not None and len(values) not in counts:
        want = " or ".join(str(c) for c in counts)
        raise InvalidArgumentError(option, text, f"{want} comma-separated values (got {len(values)})")
    if not all(math.isfinite(x) for x in values):
        raise InvalidArgumentError(option, text, "finite numbers")
    return values


def parse_joints(option: str, text: str | None) -> list[int] | None:
    """Comma-separated joint numbers (1-based); range checks happen in :class:`Partition`."""
    if text is None:
        return None
    if text.strip() in ("", "none"):
        return []
    tokens = text.replace(" ", "").split(",")
    if "" in tokens:
        raise InvalidArgumentError(
            option, text, "comma-separated joint numbers without empty entries, e.g. 1,4"
        )
    try:
        return [int(x) for x in tokens]
    except ValueError as exc:
        raise InvalidArgumentError(option, text, "comma-separated joint numbers, e.g. 1,4") from exc


def add_robot_options(
    parser: argparse.ArgumentParser, *, title: str = "robot", with_base: bool = True
) -> None:
    """``--robot --ee-frame`` and, ``with_base``, the base override ``--base-mass
    --base-inertia`` (without it, those are ``None`` in the parsed arguments, as if not
    given, so :func:`base_override` and :func:`robot_from_args` still work)."""
    group = parser.add_argument_group(title)
    group.add_argument(
        "--robot",
        default=None,
        metavar="NAME|PATH",
        help="ssrms (default), an example-robot-data arm (ur5, panda, kinova, z1) or a URDF path",
    )
    group.add_argument(
        "--ee-frame",
        default=None,
        metavar="FRAME",
        help="end-effector frame (default: the robot's; ee for SSRMS)",
    )
    if with_base:
        group.add_argument(
            "--base",
            default=None,
            metavar="PRESET",
            help="a named base: "
            + ", ".join(
                f"{name} ({mass:g} kg, diag({inertia[0]:g}) kg m^2)"
                for name, (mass, inertia) in BASE_PRESETS.items()
            ),
        )
        group.add_argument(
            "--base-mass", default=None, metavar="KG", help="override m_0 [kg] (with --base-inertia)"
        )
        group.add_argument(
            "--base-inertia",
            default=None,
            metavar="I",
            help="override I_0 about C_0 [kg m^2]: 3 values (diagonal) or 9 (row-major 3x3 SPD) "
            "(with --base-mass)",
        )
    else:
        parser.set_defaults(base=None, base_mass=None, base_inertia=None)


def add_configuration_options(parser: argparse.ArgumentParser) -> None:
    """``--q`` (joint values with units) or ``--q-deg`` (revolute joint angles [deg]), and
    ``--base-pose`` (x,y,z [m], roll,pitch,yaw [deg])."""
    group = parser.add_argument_group("state")
    values = group.add_mutually_exclusive_group()
    values.add_argument(
        "--q",
        default=None,
        metavar="VALUES",
        help="value of every arm joint with its unit, comma-separated: deg or rad for a revolute "
        "joint, m or mm for a prismatic one (e.g. 10deg,-5deg,0.1m,0deg)",
    )
    values.add_argument(
        "--q-deg",
        default=None,
        metavar="Q",
        help="joint angles q_1..q_n [deg], comma-separated, on an arm of revolute joints (default: "
        "the paper's " + ",".join(f"{x:g}" for x in PAPER_Q_DEG) + " for SSRMS, else zeros)",
    )
    group.add_argument(
        "--base-pose",
        default=None,
        metavar="POSE",
        help="base pose x,y,z [m],roll,pitch,yaw [deg] (pin.rpy; default all zero)",
    )


def add_partition_options(parser: argparse.ArgumentParser, default_passive: str = "1") -> None:
    """``--passive``, ``--active`` and ``--lock``: 1-based joint numbers, comma-separated."""
    group = parser.add_argument_group("joint failure")
    group.add_argument(
        "--passive",
        default=default_passive,
        metavar="J",
        help=f"free-swinging (passive) joints, e.g. 1,4 (default {default_passive})",
    )
    group.add_argument(
        "--active", default=None, metavar="J", help="active joints (default: every healthy joint)"
    )
    group.add_argument(
        "--lock", default=None, metavar="J", help="joints locked at their current angle, e.g. 4,7"
    )


#: The CLI's names for ``load_robot``'s ``base``, ``base_mass_kg``, ``base_inertia_kg_m2``.
BASE_FLAGS = ("--base", "--base-mass", "--base-inertia")


def base_override(args: argparse.Namespace) -> dict:
    """``load_robot`` keyword arguments for ``--base`` or ``--base-mass`` + ``--base-inertia``
    (both halves or neither: one alone is an error naming the other flag)."""
    mass = None
    if args.base_mass is not None:
        try:
            mass = float(args.base_mass)
        except ValueError as exc:
            raise InvalidArgumentError("--base-mass", args.base_mass, "a mass > 0 kg") from exc
    inertia = None
    if args.base_inertia is not None:
        values = parse_floats("--base-inertia", args.base_inertia, (3, 9))
        inertia = np.diag(values) if len(values) == 3 else np.reshape(values, (3, 3))
    mass, inertia = resolve_base(getattr(args, "base", None), mass, inertia, names=BASE_FLAGS)
    return {} if mass is None else {"base_mass_kg": mass, "base_inertia_kg_m2": inertia}


def robot_from_args(args: argparse.Namespace, locked: dict[int, float] | None = None) -> Robot:
    """Load the robot named by ``--robot`` with the base override and ``locked`` joints."""
    return load_robot(
        args.robot, locked=locked, ee_frame=getattr(args, "ee_frame", None), **base_override(args)
    )


def split_values(option: str, text: str | None) -> list[str] | None:
    """``"-30deg, 0.1 m"`` -> ``["-30deg", "0.1 m"]`` (values with units, for
    :func:`fsjf.robot.joint_units.parse_joint_value`); ``None`` stays ``None``; an empty item
    is refused naming ``option``."""
    if text is None:
        return None
    values = [x.strip() for x in text.split(",")]
    if not all(values):
        raise InvalidArgumentError(option, text, "comma-separated values with units, e.g. -30deg,0.1m")
    return values


def arm_values_from_args(args: argparse.Namespace, robot: Robot) -> np.ndarray:
    """(n_joints,) the value of every arm joint [rad | m, per joint] from ``--q`` (each with
    its unit) or ``--q-deg`` (angles [deg]; refused on a prismatic joint); default: the
    paper's configuration on the SSRMS arm, else zeros.  Locked joints are included."""
    n_joints = robot.n_joints
    if getattr(args, "q", None) is not None:
        items = split_values("--q", args.q)
        if len(items) != n_joints:
            raise InvalidArgumentError("--q", args.q, f"{n_joints} values with units, comma-separated")
        parsed = [parse_joint_value("--q", item) for item in items]
        joints = tuple(range(1, n_joints + 1))
        return np.array(joint_values_si(robot, joints, [v for v, _ in parsed], [u for _, u in parsed], "--q"))
    if args.q_deg is None:
        if robot.dh is not None and n_joints == len(PAPER_Q_DEG):
            return np.radians(PAPER_Q_DEG)
        return np.zeros(n_joints)
    degrees = np.array(parse_floats("--q-deg", args.q_deg, n_joints))
    for joint, joint_type in enumerate(robot.joint_types, start=1):
        if joint_type == "prismatic":
            raise InvalidArgumentError(
                "--q-deg",
                args.q_deg,
                f"angles for revolute joints: joint {joint} is prismatic; give "
                "every joint with its unit in --q (e.g. 0deg,0.1m,...)",
            )
    return np.radians(degrees)


def arm_values_display(robot: Robot, values_si) -> list[dict]:
    """``[{"joint", "value", "unit"}]``: each arm joint's value of ``values_si`` (n_joints,)
    [rad | m] in its display unit (deg | m)."""
    return [
        {
            "joint": j,
            "value": joint_units(robot, j).to_display(float(x)),
            "unit": joint_units(robot, j).position,
        }
        for j, x in enumerate(values_si, start=1)
    ]


def base_pose(args: argparse.Namespace) -> tuple[np.ndarray, np.ndarray]:
    """Base position (3,) [m] and roll-pitch-yaw (3,) [rad] from ``--base-pose``."""
    if getattr(args, "base_pose", None) is None:
        return np.zeros(3), np.zeros(3)
    values = parse_floats("--base-pose", args.base_pose, 6)
    return np.array(values[:3]), np.radians(values[3:])


def configuration_from_args(args: argparse.Namespace, robot: Robot, arm_values_si: np.ndarray):
    """Pinocchio q for ``robot`` from the full arm's values ``arm_values_si`` (n_joints,)
    [rad | m] (:func:`arm_values_from_args`) and ``--base-pose``."""
    model_values = np.array([arm_values_si[k - 1] for k in robot.joint_numbers], float)
    position, rpy = base_pose(args)
    return make_configuration(robot, model_values, position, rpy)


def partition_from_args(args: argparse.Namespace, n_joints: int) -> Partition:
    """The :class:`Partition` given by ``--passive``, ``--active`` and ``--lock``."""
    passive = parse_joints("--passive", args.passive) or []
    if not passive:
        raise InvalidArgumentError(
            "--passive", args.passive, "at least one passive (free-swinging) joint, e.g. 1"
        )
    active = parse_joints("--active", args.active)
    locked = parse_joints("--lock", args.lock) or []
    for option, numbers in (("--passive", passive), ("--active", active or []), ("--lock", locked)):
        for number in numbers:
            if not 1 <= number <= n_joints:
                raise JointNumberError(option, number, n_joints)
    return Partition.create(n_joints, passive, active, locked)


def output_dir(out: Path | None, default: Path, kind: OutputKind) -> Path:
    """``--out`` (or ``default`` under ``out/``, created when missing), checked before any
    work by :func:`fsjf.fileio.check_output_directory` for an output of ``kind``: new, empty
    or an earlier fsjf output of that kind (the files fsjf did not write are kept), whose
    parent exists."""
    if out is None:
        out = default
        out.parent.mkdir(exist_ok=True)
    check_output_directory(out, kind, option="--out")
    return out
