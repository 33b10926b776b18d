"""The atlas heat map: one coloured, labelled cell per (scenario, failure set)."""

from __future__ import annotations

import io

import matplotlib.colors
import matplotlib.image
import numpy as np

from fsjf.scenarios.figures.atlas_map import STATUS_COLORS, atlas_figure, cell_label, cell_note, status_grid


def _cell(scenario, failure_set, status, ratio=None, kinds=()):
    return {"scenario": scenario, "failure_set": list(failure_set), "status": status, "worst_ratio": ratio,
            "reason_kinds": list(kinds), "planner": None}  # fmt: skip


def _report(cells):
    return {
        "robot": "ssrms", "planner": "auto",
        "scenarios": list(dict.fromkeys(c["scenario"] for c in cells)),
        "failure_sets": [list(s) for s in dict.fromkeys(tuple(c["failure_set"]) for c in cells)],
        "counts": {s: sum(c["status"] == s for c in cells) for s in STATUS_COLORS},
        "cells": cells,
    }  # fmt: skip


def _pixels(png: bytes, status: str) -> int:
    image = matplotlib.image.imread(io.BytesIO(png))[..., :3]
    want = np.array(matplotlib.colors.to_rgb(STATUS_COLORS[status]))
    return int(np.sum(np.all(np.abs(image - want) < 2e-2, axis=-1)))


def test_labels_and_grid():
    cells = [
        _cell("a", (1,), "met", 0.0123),
        {**_cell("a", (2,), "missed", None, kinds=["missed"]), "planner": "ocp"},
        _cell("b", (1,), "infeasible", kinds=["rows"]),
        _cell("b", (2,), "failed"),
    ]
    grid, labels = status_grid(_report(cells))
    assert grid.tolist() == [[0, 1], [2, 3]]
    assert labels == [["0.012", "-"], ["rows", "failed"]]
    assert cell_label(_cell("a", (1,), "missed", 345.6)) == "3.5e+02"
    assert cell_label(_cell("a", (1,), "missed", kinds=["no_plan"])) == "no_plan"  # not run
    crossed = {**_cell("a", (1,), "missed", None, kinds=["missed"]), "planner": "exact", "limits_met": False}
    assert cell_label({**crossed, "worst_task_ratio": 0.5}) == "0.5"
    assert cell_note(crossed) == "exact +limits" and cell_note({**crossed, "limits_met": True}) == "exact"
    assert cell_label({**crossed, "worst_task_ratio": None, "limits_met": True}) == "-"  # not judged


def test_colours_follow_the_statuses():
    """The met colour covers more of the picture when more cells are met (the legend has each
    colour once in both)."""
    sets = [(1,), (2,), (3,)]
    one = _report(
        [_cell("a", sets[0], "met", 0.1)] + [_cell("a", s, "infeasible", kinds=["rows"]) for s in sets[1:]]
    )
    three = _report([_cell("a", s, "met", 0.1) for s in sets])
    png_one, png_three = atlas_figure(one), atlas_figure(three)
    assert png_one[:8] == b"\x89PNG\r\n\x1a\n"
    assert _pixels(png_three, "met") > 2.5 * _pixels(png_one, "met") > 0
    assert _pixels(png_one, "infeasible") > _pixels(png_three, "infeasible") > 0
    assert 0 < _pixels(png_three, "failed") < _pixels(png_three, "met") / 10  # the legend's patch only


def test_a_missed_cell_shows_its_smallest_feasible_tube_in_centimetres():
    missed = {**_cell("a", (1,), "missed", 3.0, kinds=["missed"]), "planner": "ocp", "tube_tolerance_m": 0.01}
    assert cell_note({**missed, "smallest_feasible_tube_m": 0.05}) == "ocp feasible at 5 cm"
    assert cell_note({**missed, "smallest_feasible_tube_m": None}) == "ocp no tube feasible"
    cut = {**missed, "smallest_feasible_tube_m": None, "tube_search_stopped": "the budget ran out"}
    assert cell_note(cut) == "ocp tube search cut by budget"
    # no tube was searched where CSQP's nearly feasible last iterate ran: not "no tube feasible"
    near = {**missed, "smallest_feasible_tube_m": None, "executed_plan": "csqp-nearly-feasible"}
    assert cell_note(near) == "ocp nearly feasible"
    # the task's own tube was feasible (the miss is elsewhere), or the cell was met: no note
    assert cell_note({**missed, "smallest_feasible_tube_m": 0.01}) == "ocp"
    met = {**_cell("a", (1,), "met", 0.5), "planner": "ocp", "tube_tolerance_m": 0.01}
    assert cell_note({**met, "smallest_feasible_tube_m": 0.01}) == "ocp"
    # a cell without a path tube (no tolerance recorded) says nothing of tubes
    assert cell_note({**missed, "tube_tolerance_m": None, "smallest_feasible_tube_m": None}) == "ocp"
