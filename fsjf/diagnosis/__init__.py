"""Fault detection and isolation from telemetry: the generalized-momentum residual, sampled
telemetry with sensor noise, thresholds from fault-free runs, and the decision per joint
(free-swinging, locked, partial torque loss, or not detectable yet).  Fed only by arrays and
a robot model.
"""

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use.
_LAZY = exports_by_module(
    {
        "fsjf.diagnosis.decision": (
            "COUPLED",
            "FAULT_KINDS",
            "NOT_DETECTABLE",
            "Coupled",
            "Decisions",
            "FaultDecision",
            "Undetectable",
            "decide",
            "isolate",
        ),
        "fsjf.diagnosis.observer": ("MomentumResidual", "filtered", "momentum_residual", "smoothed"),
        "fsjf.diagnosis.record": ("RecordSettings", "diagnose_record"),
        "fsjf.diagnosis.report": ("BASE_ROWS", "DiagnosisReport", "diagnose"),
        "fsjf.diagnosis.telemetry": ("Telemetry", "sample_telemetry"),
        "fsjf.diagnosis.thresholds": (
            "Crossing",
            "ResidualThresholds",
            "calibrate_thresholds",
            "channels",
            "persistent_crossings",
        ),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
