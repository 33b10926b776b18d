"""Perturbed plants: physical robots drawn around a nominal one, for robustness studies.

A controller is designed on the *nominal* robot; the simulator runs a *plant* drawn here.
Every body of the model (the base, ``model.inertias[1]``, and each arm link) is perturbed
within relative bounds, and an unknown payload can be fixed at the end-effector:

- **mass** ``m -> f m`` with ``f`` uniform in ``[1 - mass, 1 + mass]``;
- **inertia** about the centroid: the principal *second moments* of the mass distribution,
  ``sigma_k = tr(I)/2 - I_k`` (``sigma = sum m r_k^2`` along principal axis k, all >= 0
  for a real body), are each scaled by a factor uniform in ``[1 - inertia, 1 + inertia]``;
  the moments are rebuilt as ``I_k = sigma_j + sigma_l`` and the principal axes turned by
  a rotation of angle uniform in ``[0, rotation_rad]`` about a uniformly random axis.  As
  the sigmas stay >= 0, the result is SPD and meets the triangle inequality by
  construction (``I_j + I_k - I_l = 2 sigma_l >= 0``); it is checked all the same
  (:func:`fsjf.validation.check_inertia`);
- **centroid** shifted by a vector uniform in a ball of radius ``centroid`` times the
  body's radius of gyration ``sqrt(tr(I) / (2 m))`` (the rms distance of its mass from
  its centroid), so the bound is relative to the body's own size;
- **payload** of mass ``payload_kg`` (known mass, unknown placement), centroid uniform in
  a ball of radius ``payload_offset_m`` about the ee frame origin, inertia of a uniform
  box with half-sides uniform in ``[payload_size_m / 2, payload_size_m]`` in a uniformly
  random orientation.  It is rigidly attached: its spatial inertia, moved from the ee
  frame to the frame of the ee's parent joint (``frame.placement.act``), is added to that
  body's (``pin.Inertia`` addition, exact), so the plant's total mass is the nominal one
  plus ``payload_kg`` and its centre of mass moves accordingly.

A bound of zero leaves that quantity bit for bit as in the nominal model (no
recomposition), so a plant drawn with every bound zero is the nominal robot's model.
Draws come from a :class:`numpy.random.Generator`, body by body in model order, so one
seed gives one plant.  Masses [kg], lengths [m], inertias [kg m^2], angles [rad].
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.validation import check_inertia, check_mass


def _bound(name: str, value, upper: float | None = 1.0) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    ok = math.isfinite(x) and x >= 0.0 and (upper is None or x < upper)
    if not ok:
        allowed = "a number >= 0" if upper is None else f"a relative bound in [0, {upper:g})"
        raise InvalidArgumentError(name, value, allowed)
    return x


@dataclasses.dataclass(frozen=True)
class PlantUncertainty:
    """Bounds of a plant perturbation (module docstring for their meaning).

    Attributes:
        mass: relative mass bound, in [0, 1).
        inertia: relative bound of the principal second moments, in [0, 1).
        centroid: centroid shift bound, in radii of gyration, >= 0.
        rotation_rad: largest turn of the principal axes [rad], >= 0.
        base: perturb the base body (``model.inertias[1]``) too.
        payload_kg: payload mass at the ee [kg], >= 0 (0: none).
        payload_offset_m: radius of the ball holding the payload centroid [m], >= 0.
        payload_size_m: largest half-side of the payload box [m], > 0.
    """

    mass: float = 0.0
    inertia: float = 0.0
    centroid: float = 0.0
    rotation_rad: float = 0.0
    base: bool = True
    payload_kg: float = 0.0
    payload_offset_m: float = 0.5
    payload_size_m: float = 0.3

    def __post_init__(self) -> None:
        _bound("mass uncertainty", self.mass)
        _bound("inertia uncertainty", self.inertia)
        _bound("centroid uncertainty", self.centroid, None)
        _bound("rotation_rad", self.rotation_rad, math.pi)
        _bound("payload_kg", self.payload_kg, None)
        _bound("payload_offset_m", self.payload_offset_m, None)
        if not _bound("payload_size_m", self.payload_size_m, None) > 0.0:
            raise InvalidArgumentError("payload_size_m", self.payload_size_m, "a size > 0 m")

    @classmethod
    def relative(cls, bound: float, **kwargs) -> PlantUncertainty:
        """One relative ``bound`` for mass, second moments and centroid (in radii of
        gyration), and principal axes turned by at most ``bound / 2`` rad (which alone moves
        ``I`` by at most about ``bound`` times its largest moment)."""
        b = _bound("mass uncertainty", bound)
        return cls(mass=b, inertia=b, centroid=b, rotation_rad=0.5 * b, **kwargs)

    @property
    def is_zero(self) -> bool:
        """True when a draw gives back the nominal model."""
        return self.mass == self.inertia == self.centroid == self.rotation_rad == self.payload_kg == 0.0


def random_rotation(rng: np.random.Generator, max_angle_rad: float) -> np.ndarray:
    """(3, 3) rotation of angle uniform in [0, max_angle_rad] about a uniform random axis."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return pin.exp3(axis * rng.uniform(0.0, max_angle_rad))


def _in_ball(rng: np.random.Generator, radius: float) -> np.ndarray:
    """A point uniform in the ball of ``radius`` about the origin."""
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    return direction * radius * rng.uniform() ** (1.0 / 3.0)


def second_moments(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sigma (3,), axes (3, 3)): principal second moments [kg m^2] of the mass distribution
    of a body with rotational inertia ``inertia`` about its centroid, and its principal axes
    (columns); ``inertia = axes @ diag(sigma.sum() - sigma) @ axes.T``."""
    moments, axes = np.linalg.eigh(0.5 * (inertia + inertia.T))
    return 0.5 * moments.sum() - moments, axes


def perturb_inertia(
    body: pin.Inertia, u: PlantUncertainty, rng: np.random.Generator, name: str
) -> pin.Inertia:
    """One body's spatial inertia drawn within ``u``'s bounds (module docstring), checked."""
    mass, lever, inertia = body.mass, body.lever.copy(), body.inertia.copy()
    if u.mass:
        mass = check_mass(f"{name} mass", mass * rng.uniform(1.0 - u.mass, 1.0 + u.mass))
    if u.inertia or u.rotation_rad:
        sigma, axes = second_moments(body.inertia)
        if u.inertia:
            sigma = np.maximum(sigma, 0.0) * rng.uniform(1.0 - u.inertia, 1.0 + u.inertia, 3)
        if u.rotation_rad:
            axes = random_rotation(rng, u.rotation_rad) @ axes
        inertia = axes @ np.diag(sigma.sum() - sigma) @ axes.T
        inertia = check_inertia(f"{name} inertia", 0.5 * (inertia + inertia.T))
    if u.centroid:
        gyration_m = math.sqrt(max(np.trace(body.inertia), 0.0) / (2.0 * body.mass))
        lever = lever + _in_ball(rng, u.centroid * gyration_m)
    return pin.Inertia(mass, lever, inertia)


def payload_inertia(u: PlantUncertainty, rng: np.random.Generator) -> pin.Inertia:
    """The payload (a uniform box) as a spatial inertia in the ee frame."""
    half = rng.uniform(0.5 * u.payload_size_m, u.payload_size_m, 3)
    sigma = u.payload_kg * half**2 / 3.0  # second moments of a uniform box
    axes = random_rotation(rng, math.pi)
    inertia = check_inertia("payload inertia", axes @ np.diag(sigma.sum() - sigma) @ axes.T)
    return pin.Inertia(check_mass("payload mass", u.payload_kg), _in_ball(rng, u.payload_offset_m), inertia)


def perturb_robot(robot: Robot, uncertainty: PlantUncertainty, rng: np.random.Generator) -> Robot:
    """A plant: ``robot`` with every body (and the payload) drawn within ``uncertainty``.

    The nominal ``robot`` is not changed; the plant has its own model and ``data``, and its
    ``base_mass_kg`` / ``base_inertia_kg_m2`` are the drawn base's.  Raises
    InvalidArgumentError for a bad ``uncertainty``/``rng``, and InvalidMassError /
    InvalidInertiaError if a drawn body were not physical (it cannot be, by construction).
    """
    if not isinstance(uncertainty, PlantUncertainty):
        raise InvalidArgumentError("uncertainty", type(uncertainty).__name__, "a PlantUncertainty")
    if not isinstance(rng, np.random.Generator):
        raise InvalidArgumentError("rng", type(rng).__name__, "a numpy.random.Generator")
    model = pin.Model(robot.model)
    for jid in range(1, model.njoints):
        if jid == 1 and not uncertainty.base:
            continue
        name = "base" if jid == 1 else f"body of {model.names[jid]}"
        model.inertias[jid] = perturb_inertia(model.inertias[jid], uncertainty, rng, name)
    notes = robot.notes
    if uncertainty.payload_kg:
        frame = model.frames[robot.ee_frame_id]
        payload = payload_inertia(uncertainty, rng)
        model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + frame.placement.act(payload)
        notes = (*notes, f"payload {uncertainty.payload_kg:g} kg fixed at {robot.ee_frame}")
    if not uncertainty.is_zero:
        notes = (*notes, f"perturbed plant: {uncertainty}")
    u = uncertainty
    base_changed = u.base and bool(u.mass or u.inertia or u.centroid or u.rotation_rad)
    return dataclasses.replace(
        robot,
        model=model,
        data=model.createData(),
        base_mass_kg=float(model.inertias[1].mass) if base_changed else robot.base_mass_kg,
        base_inertia_kg_m2=model.inertias[1].inertia.copy() if base_changed else robot.base_inertia_kg_m2,
        notes=notes,
    )


__all__ = ["PlantUncertainty", "payload_inertia", "perturb_inertia", "perturb_robot", "second_moments"]
