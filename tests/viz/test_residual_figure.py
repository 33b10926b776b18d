"""The detector's figure: one panel per joint, written atomically, not blank."""

from __future__ import annotations

import dataclasses

import matplotlib.image
import numpy as np
import pytest

from fsjf.diagnosis.observer import MomentumResidual
from fsjf.diagnosis.report import DiagnosisReport
from fsjf.diagnosis.thresholds import ResidualThresholds
from fsjf.errors import InvalidArgumentError
from fsjf.viz.residual_figure import residual_figure, write_residual_png


def _report():
    t = np.linspace(0.0, 3.0, 301)
    r = np.zeros((t.size, 13))
    r[:, 8] = -2.0 * (1.0 - np.exp(-5.0 * np.clip(t - 1.0, 0.0, None)))
    residual = MomentumResidual(t=t, r=r, gain=np.full(13, 5.0), joint_numbers=tuple(range(1, 8)))
    levels = np.full(13, 0.1)
    thresholds = ResidualThresholds(
        levels=levels, persistence_s=0.05, factor=3.0, floor=0.1, calibration_max=np.zeros(13), runs=1
    )
    return DiagnosisReport((), (), tuple(range(1, 8)), (), residual, thresholds)


def test_one_panel_per_joint_and_a_png(tmp_path):
    fig = residual_figure(_report(), [{"t_s": 1.0, "joint": 3, "new_mode": "free"}])
    assert len(fig.axes) == 7
    path = write_residual_png(_report(), tmp_path / "residuals.png")
    image = matplotlib.image.imread(path)
    assert image.shape[0] > 500 and float(image[..., :3].var()) > 1e-3
    assert [p.name for p in tmp_path.iterdir()] == ["residuals.png"]
    with pytest.raises(InvalidArgumentError):
        write_residual_png(_report(), tmp_path / "missing" / "r.png")


def test_the_smoothed_channel_is_drawn_where_the_thresholds_have_one():
    plain = residual_figure(_report())
    report = _report()
    thresholds = dataclasses.replace(
        report.thresholds, smoothing_per_s=5.0, smoothed_levels=np.full(13, 0.05)
    )
    both = residual_figure(dataclasses.replace(report, thresholds=thresholds))
    assert [len(ax.lines) for ax in both.axes] == [len(ax.lines) + 3 for ax in plain.axes]
    third = both.axes[2].lines[len(plain.axes[2].lines)]
    assert third.get_label() == "smoothed" and third.get_ydata().min() < -1.0
