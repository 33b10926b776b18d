"""The files of a scenario run: ``result.npz``, the figures, ``replay.html`` and ``summary.json``."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from fsjf.fileio import OutputKind, atomic_write_text, output_directory
from fsjf.robot.model import Robot
from fsjf.scenarios.figures import FIGURES, scenario_figures
from fsjf.scenarios.runner import ScenarioRun
from fsjf.sim.results import save_result

#: ``(robot, result_npz_path, html_path) -> html_path``: e.g. :func:`fsjf.viz.write_replay_html`.
HtmlWriter = Callable[[Robot, Path, Path], Path]

#: The output directories fsjf writes (:func:`fsjf.fileio.output_directory`): a scenario run
#: (:func:`write_outputs`), ``fsjf robust`` and ``fsjf atlas``, each with every file name it
#: writes (or older fsjf wrote) there.
RUN_OUTPUT = OutputKind(
    "run", "summary.json", frozenset({"result.npz", "replay.html", "summary.json", *FIGURES})
)
ROBUST_OUTPUT = OutputKind("robust", "robust.json", frozenset({"robust.md", "robust.png", "robust.json"}))
ATLAS_OUTPUT = OutputKind("atlas", "atlas.json", frozenset({"atlas.md", "atlas.png", "atlas.json"}))
FDI_OUTPUT = OutputKind("fdi", "fdi.json", frozenset({"fdi.json", "fdi.md", "fdi.png"}))


def write_outputs(
    run: ScenarioRun, out_dir: str | Path, html_writer: HtmlWriter | None = None, *, figures: bool = True
) -> list[Path]:
    """Write result.npz, the figures, replay.html (with ``html_writer``) and summary.json into ``out_dir``.

    Args:
        run: what :func:`fsjf.scenarios.runner.run_scenario` returned.
        out_dir: the output directory: new, empty, or an earlier run's output (files there
            that fsjf did not write are kept; :func:`fsjf.fileio.check_output_directory`).
        html_writer: writes the self-contained replay page, usually
            :func:`fsjf.viz.write_replay_html` (the viewer is a layer above the scenarios,
            so it is handed in); ``None`` writes no page.
        figures: ``False`` writes no PNG figure (for batch runs; matplotlib takes ~1 s of CPU
            a figure), and ``summary["files"]`` lists none.

    Returns:
        The paths written, ``summary.json`` last (the files hold SI units, angles [deg] in
        ``_deg`` keys; the result's arrays q (N, nq), v (N, nv)).

    All or nothing (:func:`fsjf.fileio.output_directory`): a failure or Ctrl-C while the files
    are written leaves ``out_dir`` as it was, never a mix of two runs; fsjf's files of an
    earlier run that this one does not write are removed, and the user's are kept.

    Raises:
        InvalidArgumentError: ``out_dir`` holds files fsjf did not write and no manifest, or
            another kind of output (before anything is written).
    """
    out = Path(out_dir)
    with output_directory(out, RUN_OUTPUT) as tmp:
        names = [save_result(tmp / "result.npz", run.physics).name]
        if figures:
            names += [p.name for p in scenario_figures(run, tmp)]
        if html_writer is not None:
            names.append(html_writer(run.robot, tmp / "result.npz", tmp / "replay.html").name)
        names.append("summary.json")
        run.summary["files"] = [str(out / name) for name in names]
        atomic_write_text(tmp / "summary.json", json.dumps(run.summary, indent=2, allow_nan=False) + "\n")
    return [out / name for name in names]
