"""The ``[detect]`` table of an event scenario: fault detection in the loop, its settings.

TOML schema (every key optional; ``fsjf run NAME --detect`` is ``[detect]`` with the defaults)::

    [detect]                      the controller keeps commanding a failed joint until the
                                  momentum observer detects and isolates it; the recovery
                                  re-plan starts then, under the failure set it isolated
    rate_hz = 100.0               telemetry and control rate [Hz] > 0 (a digital controller:
                                  its torques are held between samples, as the observer assumes)
    gain_per_s = 5.0              observer gain K_O [1/s] > 0 (time constant 1 / K_O)
    smoothing_per_s = 5.0         the smoothed residual's second pole K_S [1/s] >= 0 (0: the
                                  raw residual only; :mod:`fsjf.diagnosis.thresholds`)
    noise_deg = 0.0               joint-angle noise std [deg] >= 0
    noise_deg_s = 0.0             joint- and base-rate noise std [deg/s] >= 0
    mass_uncertainty = 0.0        the observer's model: link masses, inertias and centroids
                                  perturbed by this relative bound in [0, 1) (seeded), the
                                  plant is the scenario's
    seed = 0                      noise and model seed (whole number >= 0)
    calibration_runs = 3          fault-free noise draws that set the levels (whole number >= 1)
    factor = 3.0                  level = factor x max |r| fault-free + floor_nm (factor >= 1)
    floor_nm = 0.1                [N m] >= 0
    persistence_s = 0.05          a detection needs |r| above its level this long [s] > 0
    watch_s = 5.0                 the observer watches this long after the last timed event [s]
                                  > 0; a failure not detected by then has no recovery

The rules behind these numbers are :mod:`fsjf.diagnosis`'s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from fsjf.errors import ScenarioError


@dataclass(frozen=True)
class DetectSettings:
    """Fault detection in the loop (module docstring: meaning and units of each field)."""

    rate_hz: float = 100.0
    gain_per_s: float = 5.0
    smoothing_per_s: float = 5.0
    noise_deg: float = 0.0
    noise_deg_s: float = 0.0
    mass_uncertainty: float = 0.0
    seed: int = 0
    calibration_runs: int = 3
    factor: float = 3.0
    floor_nm: float = 0.1
    persistence_s: float = 0.05
    watch_s: float = 5.0

    def as_dict(self) -> dict:
        """JSON-ready, the keys of the ``[detect]`` table."""
        return asdict(self)


#: key -> (allowed, test) for the numbers of the table.
_RULES = {
    "rate_hz": ("a finite rate > 0 Hz", lambda x: x > 0.0),
    "gain_per_s": ("a finite gain > 0 1/s", lambda x: x > 0.0),
    "smoothing_per_s": ("a finite pole >= 0 1/s (0: the raw residual only)", lambda x: x >= 0.0),
    "noise_deg": ("a finite std >= 0 deg", lambda x: x >= 0.0),
    "noise_deg_s": ("a finite std >= 0 deg/s", lambda x: x >= 0.0),
    "mass_uncertainty": ("a relative bound in [0, 1)", lambda x: 0.0 <= x < 1.0),
    "factor": ("a finite factor >= 1", lambda x: x >= 1.0),
    "floor_nm": ("a finite floor >= 0 N m", lambda x: x >= 0.0),
    "persistence_s": ("a finite window > 0 s", lambda x: x > 0.0),
    "watch_s": ("a finite window > 0 s", lambda x: x > 0.0),
}
_WHOLE = {"seed": 0, "calibration_runs": 1}
DETECT_KEYS = tuple(DetectSettings.__dataclass_fields__)


def parse_detect(table: Any, source: str) -> dict | None:
    """The ``[detect]`` table as a JSON-ready dict of every setting (defaults filled in), or
    ``None`` when the scenario has none (``table`` is ``None``).

    Raises:
        ScenarioError: naming ``detect.<key>``, the value and what is allowed.
    """
    if table is None:
        return None
    if table is True:  # run_scenario(detect=True), fsjf run --detect
        return DetectSettings().as_dict()
    if not isinstance(table, Mapping):
        raise ScenarioError.for_key(source, "detect", f"expected a table, got {table!r}")
    values: dict = {}
    for key, value in table.items():
        if key not in DETECT_KEYS:
            raise ScenarioError.for_key(
                source, f"detect.{key}", f"unknown; allowed: {', '.join(DETECT_KEYS)}"
            )
        if key in _WHOLE:
            low = _WHOLE[key]
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ScenarioError.for_key(
                    source, f"detect.{key}", f"expected a whole number >= {low}, got {value!r}"
                )
            values[key] = value
            continue
        allowed, test = _RULES[key]
        number = value if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan
        if not (math.isfinite(number) and test(float(number))):
            raise ScenarioError.for_key(source, f"detect.{key}", f"expected {allowed}, got {value!r}")
        values[key] = float(number)
    return DetectSettings(**values).as_dict()


__all__ = ["DETECT_KEYS", "DetectSettings", "parse_detect"]
