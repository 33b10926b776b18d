"""``fsjf identify RESULT.npz``: inertial parameters from a recorded run's momentum.

The run (``fsjf excite``, or any run that starts at rest with no external force) is sampled as
telemetry at ``--rate-hz`` with seeded noise (``--noise-rad`` on the joint angles [rad], on the
joint and base rates [rad/s, m/s]), low-passed when noisy, and identified against the robot
the result names, taken as the nominal model (:func:`fsjf.scenarios.studies.identification.identify_run`):
``--unknown payload`` (default) estimates the body that carries the ee, ``--unknown all``
every identifiable combination, the base's mass fixing the scale.  Prints the estimate with
its standard deviations, the fit's residual, the parameters that cannot be identified and,
where the record holds the plant's true parameters, the errors.  Exit 0 with an estimate,
2 on bad input (a record that does not identify the unknown parameters names them).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from fsjf.cli.options import number_arg
from fsjf.errors import InvalidArgumentError


def build_parser(parser: argparse.ArgumentParser) -> None:
    """Fill in the ``fsjf identify`` parser: description, options and ``func``."""
    parser.description = (
        "Identify inertial parameters (a payload, or every identifiable combination) from a run's "
        "total momentum, which stays zero from rest: no torque is measured."
    )
    parser.add_argument("result", metavar="RESULT.npz", help="a result of fsjf excite (or a run from rest)")
    parser.add_argument(
        "--unknown", choices=("payload", "all"), default="payload",
        help="what is unknown: the ee's body (payload, default) or every parameter but the base mass",
    )  # fmt: skip
    parser.add_argument(
        "--noise-rad", type=number_arg, default=0.0, metavar="S",
        help="noise std on joint angles [rad] and on joint and base rates [rad/s, m/s] (default 0)",
    )  # fmt: skip
    parser.add_argument(
        "--rate-hz", type=number_arg, default=100.0, metavar="F", help="telemetry rate [Hz] (default 100)"
    )
    parser.add_argument(
        "--cutoff-hz", type=number_arg, default=None, metavar="F",
        help="low-pass cutoff [Hz] (default 1 Hz with noise, none without)",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="noise seed (default 0)")
    parser.add_argument(
        "--robot", default=None, metavar="PATH", help="URDF (or robot name) to use instead of the result's"
    )
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.set_defaults(func=run)


def _settings(args: argparse.Namespace):
    from fsjf.scenarios.studies.identification import IdentificationSettings

    if args.seed < 0:
        raise InvalidArgumentError("--seed", args.seed, "a whole number >= 0")
    flags = {"angle_noise_rad": "--noise-rad", "rate_noise_rad_s": "--noise-rad"}
    flags.update(rate_hz="--rate-hz", cutoff_hz="--cutoff-hz")
    try:
        return IdentificationSettings(
            unknown=args.unknown,
            rate_hz=args.rate_hz,
            angle_noise_rad=args.noise_rad,
            rate_noise_rad_s=args.noise_rad,
            seed=args.seed,
            cutoff_hz=args.cutoff_hz,
        )
    except InvalidArgumentError as exc:
        raise InvalidArgumentError(flags.get(exc.name, exc.name), exc.value, exc.allowed) from None


def run(args: argparse.Namespace) -> int:
    from fsjf.scenarios.studies.identification import identify_run
    from fsjf.sim.results import load_result
    from fsjf.viz.replay_data import robot_for_result

    settings = _settings(args)
    result = load_result(args.result)
    robot = robot_for_result(result, urdf=args.robot)
    if not np.allclose(result.v[0], 0.0, atol=1e-12):
        raise InvalidArgumentError(
            args.result, f"<starts at |v| = {np.abs(result.v[0]).max():.3g}>", "a run that starts at rest"
        )
    try:
        found = identify_run(robot, result, settings)
    except InvalidArgumentError as exc:
        if exc.name == "rate_hz":
            allowed = (
                "a rate whose sample times are among the record's (its own rate, or one that divides it)"
            )
            raise InvalidArgumentError("--rate-hz", exc.value, allowed) from None
        if exc.name == "cutoff_hz":
            raise InvalidArgumentError("--cutoff-hz", exc.value, exc.allowed) from None
        raise
    report = report_dict(found, robot, result.metadata.get("plant_parameters"))
    if args.json:
        print(json.dumps(report, indent=2, allow_nan=False))
    else:
        print(format_report(report))
    return 0


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _std(est, k: int) -> float | None:
    """The standard deviation of parameter ``k`` where the estimate has one (least squares)."""
    return _finite(est.std[k]) if hasattr(est, "std") else None


def report_dict(found, robot, truth=None) -> dict:
    """JSON-ready report of a :class:`~fsjf.scenarios.studies.identification.RunIdentification`
    against the nominal ``robot``; ``truth`` (P,) the plant's parameters, when known, adds the
    errors (of each estimated body and, for a payload, of the payload itself)."""
    est, ident = found.estimate, found.identifiability
    unknown = [int(k) for k in est.unknown]
    out = {
        "settings": {k: getattr(found.settings, k) for k in found.settings.__dataclass_fields__},
        "samples": found.samples,
        "method": est.method,
        "consistent": bool(est.consistent),
        "residual_norm": est.residual_norm,
        "rank": int(ident.rank),
        "analysed": len(ident.columns),
        "condition_number": _finite(est.condition),
        "not_identifiable": list(ident.dependent),
        "estimate": {est.names[k]: {"value": float(est.estimate[k]), "std": _std(est, k)} for k in unknown},
        "payload": None,
        "errors": None,
    }
    p = found.payload
    if p is not None:
        out["payload"] = {
            "mass_kg": p.mass_kg,
            "mass_std_kg": _finite(p.mass_std_kg),
            "centroid_ee_m": None if p.centroid_ee_m is None else p.centroid_ee_m.tolist(),
            "inertia_kg_m2": None if p.inertia_kg_m2 is None else p.inertia_kg_m2.tolist(),
            "consistent": bool(p.consistent),
        }
    if truth is not None and hasattr(est, "error_against"):
        truth = np.asarray(truth, dtype=float)
        errors = est.error_against(truth)
        out["errors"] = {
            "bodies": [
                {k: (_finite(v) if isinstance(v, (float, np.floating)) else v) for k, v in vars(b).items()}
                for b in errors.bodies
            ],
            "payload": None if p is None else _payload_errors(p, robot, truth),
        }
    return out


def _payload_errors(p, robot, truth) -> dict:
    """The payload's own errors: its truth is the plant's body minus the nominal one, in the ee frame."""
    from fsjf.identify.physical import centroidal, change_frame_matrix
    from fsjf.identify.regressor import body_columns, parameter_vector

    cols = body_columns(robot, p.body)
    frame = robot.model.frames[robot.ee_frame_id]
    mass, centroid, inertia = centroidal(
        change_frame_matrix(frame.placement) @ (truth[cols] - parameter_vector(robot)[cols])
    )
    out = {
        "true_mass_kg": float(mass),
        "mass_rel_pct": _finite(100.0 * abs(p.mass_kg - mass) / mass) if mass > 0 else None,
    }
    if centroid is not None and p.centroid_ee_m is not None:
        out["centroid_error_m"] = float(np.linalg.norm(p.centroid_ee_m - centroid))
        out["inertia_rel_pct"] = float(
            100.0 * np.linalg.norm(p.inertia_kg_m2 - inertia) / np.linalg.norm(inertia)
        )
    return out


def format_report(r: dict) -> str:
    lines = [
        f"{r['samples']} samples; {r['method']} fit, {'physically consistent' if r['consistent'] else 'NOT consistent'}; "
        f"rank {r['rank']} of {r['analysed']} analysed parameters, condition number {r['condition_number']:.3g}; "
        f"residual {r['residual_norm']:.3g} (whitened momentum)"
    ]
    p = r["payload"]
    if p is not None:
        lines.append(f"payload: {p['mass_kg']:.4g} kg (std {p['mass_std_kg']:.2g} kg)")
        if p["centroid_ee_m"] is not None:
            lines.append(
                "  centroid in the ee frame [m]: " + ", ".join(f"{x:.4g}" for x in p["centroid_ee_m"])
            )
            rows = ["[" + ", ".join(f"{x:.4g}" for x in row) + "]" for row in p["inertia_kg_m2"]]
            lines.append("  inertia about its centroid, ee axes [kg m^2]: " + " ".join(rows))
    else:
        for name, e in r["estimate"].items():
            std = "-" if e["std"] is None else f"{e['std']:.2g}"
            lines.append(f"  {name}: {e['value']:.6g} (std {std})")
    if r["not_identifiable"]:
        lines.append(
            f"not identifiable on their own ({len(r['not_identifiable'])}: combinations of the others): "
            + ", ".join(r["not_identifiable"])
        )
    if r["errors"] and r["errors"]["payload"]:
        e = r["errors"]["payload"]
        mass = "-" if e["mass_rel_pct"] is None else f"{e['mass_rel_pct']:.3g} %"
        text = f"error against the plant's payload ({e['true_mass_kg']:.4g} kg): mass {mass}"
        if "centroid_error_m" in e:
            text += f", centroid {1e3 * e['centroid_error_m']:.3g} mm, inertia {e['inertia_rel_pct']:.3g} % (Frobenius)"
        lines.append(text)
    elif r["errors"]:
        for b in r["errors"]["bodies"]:
            lines.append(
                f"error against the plant, {b['label']}: mass {b['mass_rel_pct']} %, centroid "
                f"{b['centroid_error_m']} m, inertia {b['inertia_rel_pct']} %"
            )
    return "\n".join(lines)


__all__ = ["build_parser", "format_report", "report_dict", "run"]
