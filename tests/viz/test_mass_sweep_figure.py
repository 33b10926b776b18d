"""Fig 11 (the mass sweep plot): labelled, log axes, both forms, written atomically."""

from __future__ import annotations

import pytest

from fsjf.analysis.sampling import RobotSpec
from fsjf.analysis.sweeps import mass_sweep
from fsjf.errors import InvalidArgumentError
from fsjf.viz.mass_sweep_figure import mass_sweep_figure, write_mass_sweep_png


@pytest.fixture(scope="module")
def sweep():
    return mass_sweep(RobotSpec.create(), (1e2, 1e4, 1e6), samples=128, seed=1, jobs=1)


def test_figure_is_labelled(sweep):
    fig = mass_sweep_figure(sweep)
    axes = fig.get_axes()
    assert len(axes) == 2
    title = fig._suptitle.get_text()
    assert "Fig 11" in title and "m_c" in title
    for ax, quantity in zip(axes, ("w_{PA}^g", "eta_{PA}^g"), strict=True):
        assert ax.get_yscale() == "log"
        assert "lg" in ax.get_xlabel() and "kg" in ax.get_xlabel()
        assert quantity in ax.get_ylabel() and "dimensionless" in ax.get_ylabel()
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any("exact" in t for t in labels) and any("paper" in t for t in labels)


def test_png_is_written(sweep, tmp_path):
    path = write_mass_sweep_png(sweep, tmp_path / "fig11.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert [p.name for p in tmp_path.iterdir()] == ["fig11.png"]  # no temporary left behind


def test_png_directory_must_exist(sweep, tmp_path):
    with pytest.raises(InvalidArgumentError):
        write_mass_sweep_png(sweep, tmp_path / "missing" / "fig11.png")
