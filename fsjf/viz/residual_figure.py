"""The fault detector's figure: each joint's momentum residual against its level.

One panel per arm joint: the residual ``r_k`` [N m] (:class:`fsjf.diagnosis.MomentumResidual`),
its detection level ``+-level_k`` (dashed), the smoothed channel and its level (orange, dotted)
where the thresholds have one (:mod:`fsjf.diagnosis.thresholds`), the true mode changes of that joint where the
record has them (grey vertical lines) and the detection (red vertical line, labelled with the
kind).  Built on :class:`matplotlib.figure.Figure` (Agg, no pyplot state).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from fsjf.fileio import atomic_write_bytes, check_output_dir
from fsjf.viz.mass_sweep_figure import figure_png_bytes


def residual_figure(report, true_events: Sequence[dict] = ()):
    """The figure of a :class:`~fsjf.diagnosis.DiagnosisReport` (module docstring).

    Args:
        report: the detector's report (its ``residual`` and ``thresholds``).
        true_events: the record's mode changes, ``{"t_s", "joint", "new_mode"}`` dicts (the
            metadata's ``mode_events``), drawn where given.
    """
    from matplotlib.figure import Figure

    from fsjf.diagnosis.thresholds import channels

    res, levels = report.residual, report.thresholds.levels
    smooth = channels(res, report.thresholds).get("smoothed")
    joints = res.joint_numbers
    detected = {f.joint: f for f in report.faults}
    fig = Figure(figsize=(10.0, 1.6 * len(joints) + 0.8), dpi=100, layout="constrained")
    axes = fig.subplots(len(joints), 1, sharex=True, squeeze=False)[:, 0]
    for ax, k in zip(axes, joints, strict=True):
        row = res.row(k)
        ax.plot(res.t, res.r[:, row], color="tab:blue", linewidth=1.0, label=f"$r_{{{k}}}$")
        for sign in (1.0, -1.0):
            ax.axhline(sign * levels[row], color="tab:gray", linestyle="--", linewidth=0.8)
        if smooth is not None:
            ax.plot(res.t, smooth[0].r[:, row], color="tab:orange", linewidth=1.0, label="smoothed")
            for sign in (1.0, -1.0):
                ax.axhline(sign * smooth[1][row], color="tab:orange", linestyle=":", linewidth=0.8)
        for event in true_events:
            if int(event.get("joint", -1)) == k and float(event.get("t_s", 0.0)) > float(res.t[0]):
                ax.axvline(float(event["t_s"]), color="black", alpha=0.5, linewidth=1.0)
                ax.annotate(f"becomes {event.get('new_mode')}", (float(event["t_s"]), 0.0), fontsize=7)
        if k in detected:
            fault = detected[k]
            ax.axvline(fault.detected_s, color="tab:red", linewidth=1.2)
            ax.set_title(
                f"joint {k}: {fault.kind}, detected at {fault.detected_s:.3f} s ({fault.channel} channel)",
                fontsize=8,
                loc="left",
            )
        ax.set_ylabel(f"$r_{{{k}}}$ [N m]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    smoothed_note = ", smoothed residual and its level (orange)" if smooth is not None else ""
    fig.suptitle(
        f"momentum residual per joint, its level (dashed){smoothed_note}, true events (grey), detections (red)"
    )
    return fig


def write_residual_png(report, path: str | Path, true_events: Sequence[dict] = ()) -> Path:
    """Write :func:`residual_figure` to ``path`` atomically (the directory must exist)."""
    path = check_output_dir(path)
    return atomic_write_bytes(path, figure_png_bytes(residual_figure(report, true_events)))


__all__ = ["residual_figure", "write_residual_png"]
