"""Inertial-parameter identification from the momentum of a free-floating system (issue 26):

- :mod:`~fsjf.identify.regressor`: the momentum regressor ``Y(q, v)`` (6, P) with
  ``Y pi`` = the total spatial momentum, stacked over samples; parameter vectors, names,
  units, body numbers, and a robot with other parameters;
- :mod:`~fsjf.identify.base_parameters`: which parameters (or combinations) a stacked
  regressor identifies: rank, base parameters, named null space, condition number;
- :mod:`~fsjf.identify.physical`: one body's pseudo-inertia, physical consistency, frame changes;
- :mod:`~fsjf.identify.estimate`: the physically consistent estimate of unknown bodies (a
  payload) from zero-momentum samples, with its covariance, and the payload in the ee frame;
- :mod:`~fsjf.identify.combinations`: every identifiable combination at once (all bodies
  uncertain), by a truncated least-squares step from the nominal model;
- :mod:`~fsjf.identify.excitation`: the excitation motion of the active joints and its tracker.

Fed only by arrays and a robot model.
"""

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use.
_LAZY = exports_by_module(
    {
        "fsjf.identify.regressor": (
            "body_columns",
            "body_labels",
            "body_numbers",
            "momentum_regressor",
            "parameter_names",
            "parameter_units",
            "parameter_vector",
            "payload_body",
            "stacked_regressor",
            "with_parameters",
        ),
        "fsjf.identify.base_parameters": (
            "RANK_RTOL",
            "Identifiability",
            "body_identifiability",
            "identifiable_parameters",
            "typical_scale",
        ),
        "fsjf.identify.physical": ("is_consistent", "pseudo_inertia"),
        "fsjf.identify.combinations": ("COMBINATIONS_RCOND", "CombinationEstimate", "estimate_combinations"),
        "fsjf.identify.estimate": (
            "BodyError",
            "EstimateErrors",
            "ParameterEstimate",
            "PayloadEstimate",
            "estimate_parameters",
            "payload_from_estimate",
        ),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
