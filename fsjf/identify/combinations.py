"""Every identifiable combination at once: a truncated least-squares step from the nominal model.

When every body is uncertain, the zero-momentum equations ``Y pi = 0`` (6N, P) identify only
r < P combinations of the parameters (58 of 80 on SSRMS; :mod:`fsjf.identify.base_parameters`),
and one parameter must be known to fix their scale (the base's mass).  The other directions
leave no trace in the momentum, and none in the joint torques either (measured on SSRMS: the
torque regressor ``pin.computeJointTorqueRegressor`` of random states has the same rank, 59,
and is exactly zero on the momentum's null directions), so the mass matrix ``M(q)`` and the
bias forces of the system are fixed by the identifiable combinations alone.

:func:`estimate_combinations` therefore takes the smallest step ``dpi`` from the nominal
parameters (with the known ones set) that fits the samples, in columns scaled by
:func:`~fsjf.identify.base_parameters.typical_scale` (D)::

    dpi = D argmin |x|  subject to  min |Y_u D x + Y pi_prior|      (truncated SVD of Y_u D)

keeping the singular directions above ``rcond`` times the largest.  Directions the samples do
not see stay nominal.  The truncation is the regularisation.  Measured with
``python scripts/identify_arm.py --plants 2`` (pd-regulate's arm on the light base, 20 % mass
uncertainty on every body and a 20 kg payload, a 15 s excitation), the error of the joint block
of ``M^-1`` over the run, against the nominal model's 3750-4140 % (the payload on the wrist):

| telemetry noise | rcond 1e-10 | rcond 1e-6 | rcond 1e-4 |
|---|---|---|---|
| none | 2.5 %, 2.4 % | 2.5 %, 2.6 % | 1.1 %, 30 % |
| 1e-5 (filtered) | > 1e13 % | > 3e4 % | 13 %, 135 % |
| 1e-4 (filtered) | > 1e13 % | > 2e4 % | 137 %, 146 % |

So the default, 1e-6, is for noise-free telemetry; with noise, this excitation does not
identify the whole arm (with noise the scale direction shows in the data, rank 59, and the small
singular directions carry the noise).

The split among the bodies is one of many, so a body may be unphysical on its own (its mass
negative, say) while ``M(q)`` is right: build the controller's model with
``with_parameters(robot, pi, physical=False)`` and use it for crba and rnea, not for aba.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsjf.errors import InvalidArgumentError
from fsjf.identify.base_parameters import typical_scale
from fsjf.identify.physical import is_consistent
from fsjf.identify.regressor import body_numbers, check_parameter_vector, parameter_names
from fsjf.validation import as_finite_array

#: Singular directions kept: above this fraction of the largest (module docstring).
COMBINATIONS_RCOND = 1e-6


@dataclass(frozen=True)
class CombinationEstimate:
    """What :func:`estimate_combinations` found.

    Attributes:
        estimate: (P,) nominal parameters plus the step (the known ones as given).
        names: (P,) their names.
        unknown: (u,) indices of the columns that were free.
        rank: the singular directions kept.
        singular_values: (u,) of the scaled unknown columns, largest first.
        residual_norm: ``|Y estimate|`` (in the rows' units, e.g. whitened).
        prior_residual_norm: ``|Y prior|``, the nominal model's.
        consistent_bodies: (B,) per body: m > 0 and a PSD pseudo-inertia.
        rcond: the truncation used.
        method: ``"truncated-svd"``.
    """

    estimate: np.ndarray
    names: tuple[str, ...]
    unknown: np.ndarray
    rank: int
    singular_values: np.ndarray
    residual_norm: float
    prior_residual_norm: float
    consistent_bodies: tuple[bool, ...]
    rcond: float
    method: str = "truncated-svd"

    @property
    def consistent(self) -> bool:
        """Every body physical on its own (not needed for M(q): module docstring)."""
        return all(self.consistent_bodies)

    @property
    def condition(self) -> float:
        """Condition number of the kept directions."""
        return float(self.singular_values[0] / self.singular_values[self.rank - 1])


def estimate_combinations(
    model_or_robot, y, prior, unknown, *, rcond: float = COMBINATIONS_RCOND
) -> CombinationEstimate:
    """The truncated least-squares step of the module docstring.

    Args:
        model_or_robot: the nominal model (names, scales).
        y: (6N, P) stacked (and possibly whitened) regressor.
        prior: (P,) the nominal parameters with the known ones set to their known values.
        unknown: (u,) indices of the free columns (not every one: the scale needs a known one).
        rcond: kept singular directions, relative to the largest, in (0, 1).

    Returns:
        A :class:`CombinationEstimate`: the (P,) estimate [kg, kg m, kg m^2] and the fit's numbers.

    Raises:
        InvalidArgumentError: every column free, no column free, ``rcond`` outside (0, 1), or
            samples that see none of the free columns; ShapeError / NonFiniteError for bad arrays.
    """
    names = parameter_names(model_or_robot)
    p = len(names)
    y = as_finite_array("Y", y, (-1, p))
    prior = check_parameter_vector(model_or_robot, prior, "prior")
    unknown = np.unique(np.asarray(unknown, dtype=int))
    if unknown.size == 0 or unknown.min() < 0 or unknown.max() >= p:
        raise InvalidArgumentError("unknown", unknown.tolist()[:5], f"column indices in [0, {p})")
    if unknown.size == p:
        raise InvalidArgumentError(
            "unknown",
            f"all {p} parameters",
            "at least one known parameter (Y pi = 0 fixes pi only up to scale)",
        )
    if not (0.0 < float(rcond) < 1.0):
        raise InvalidArgumentError("rcond", rcond, "a fraction in (0, 1)")
    scale = typical_scale(model_or_robot)[unknown]
    u_mat, sing, vt = np.linalg.svd(y[:, unknown] * scale, full_matrices=False)
    if not sing[0] > 0.0:
        raise InvalidArgumentError(
            "Y", "<zero on the free columns>", "samples whose motion excites the free parameters"
        )
    kept = int(np.sum(sing > float(rcond) * sing[0]))
    residual0 = -(y @ prior)
    step = vt[:kept].T @ ((u_mat[:, :kept].T @ residual0) / sing[:kept])
    estimate = prior.copy()
    estimate[unknown] += scale * step
    consistent = tuple(
        bool(is_consistent(estimate[10 * k : 10 * k + 10])) for k in range(len(body_numbers(model_or_robot)))
    )
    return CombinationEstimate(
        estimate=estimate,
        names=names,
        unknown=unknown,
        rank=kept,
        singular_values=sing,
        residual_norm=float(np.linalg.norm(y @ estimate)),
        prior_residual_norm=float(np.linalg.norm(residual0)),
        consistent_bodies=consistent,
        rcond=float(rcond),
    )


__all__ = ["COMBINATIONS_RCOND", "CombinationEstimate", "estimate_combinations"]
