"""Matplotlib figures (Agg backend, no pyplot state).  For now: Fig 11, the mass sweep.

Figures are built on :class:`matplotlib.figure.Figure` directly and written atomically
(rendered into memory, then :func:`fsjf.fileio.atomic_write_bytes`).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from fsjf.analysis.sweeps import MassSweep
from fsjf.fileio import atomic_write_bytes, check_output_dir

_STYLE = {
    "exact": {"marker": "o", "linestyle": "-", "color": "tab:blue", "label": r"exact ($\tau_P = 0$)"},
    "paper": {"marker": "s", "linestyle": "--", "color": "tab:red", "label": "paper (eqs 14, 49, 52)"},
}
_PANELS = (
    ("w_pA", r"$w_{PA}^g$ (dimensionless)", r"first order: $w_{PA}^g$"),
    ("eta_pA", r"$\eta_{PA}^g$ (dimensionless)", r"second order: $\eta_{PA}^g$"),
)


def mass_sweep_figure(sweep: MassSweep):
    """Fig 11: ``w_PA^g`` and ``eta_PA^g`` against ``lg m_c``, both forms, log y axes, with
    +-1 standard error bars.  Returns a :class:`matplotlib.figure.Figure`."""
    from matplotlib.figure import Figure

    lg = np.log10(np.asarray(sweep.masses_kg, dtype=float))
    fig = Figure(figsize=(10.0, 4.2), dpi=120, layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, (name, ylabel, title) in zip(axes, _PANELS, strict=True):
        for form in sweep.forms:
            mean, err = sweep.series(form, name)
            keep = np.isfinite(mean) & (mean > 0.0)
            if not np.any(keep):
                continue
            yerr = np.where(np.isfinite(err[keep]), err[keep], 0.0)
            ax.errorbar(lg[keep], mean[keep], yerr=yerr, capsize=3, **_STYLE[form])
        ax.set_yscale("log")
        ax.set_xlabel(r"$\lg\, m_c$  ($m_c$ in kg; $m_0 = m_c$, $I_0 = m_c E$ kg m$^2$)")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.set_xticks(lg)
        ax.legend()
    first = sweep.reports[0]
    fig.suptitle(
        r"Fig 11: global coupling $w_{PA}^g$ and $\eta_{PA}^g$ vs base equivalent mass $m_c$ "
        f"(passive {list(first.passive)}, {first.samples} {first.sampler} samples per mass)"
    )
    return fig


def figure_png_bytes(fig) -> bytes:
    """The figure rendered as PNG (Agg), in memory."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def write_mass_sweep_png(sweep: MassSweep, path: str | Path) -> Path:
    """Write :func:`mass_sweep_figure` to ``path`` atomically.  Raises
    :class:`~fsjf.errors.InvalidArgumentError` when the directory does not exist."""
    path = check_output_dir(path)
    return atomic_write_bytes(path, figure_png_bytes(mass_sweep_figure(sweep)))


__all__ = ["figure_png_bytes", "mass_sweep_figure", "write_mass_sweep_png"]
