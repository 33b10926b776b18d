"""scripts/results_exact.py: which reason a track-ee run gets (a task matrix singular from the
start, one that comes near singular on the way, or an exact motion that leaves the range)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))

from results_exact import _stop, why  # noqa: E402

from fsjf.sim.budget import BUDGET_STATUS  # noqa: E402


def _summary(monitor, path=1e-11, turn=1e-10, use=1.5, met=False, status=0):
    return {
        "task": [
            {"name": "ee_path_deviation", "reached": path, "met": path <= 0.01},
            {"name": "ee_orientation_path_deviation", "reached": turn, "met": turn <= 0.1},
            {
                "name": "joint_position_limits",
                "reached": 274.5,
                "ratio": use,
                "met": use <= 1.0,
                "at_joint": 3,
            },
        ],
        "task_pd": monitor,
        "task_met": met,
        "status": status,
    }


REGULAR = {"near_singularity": False, "sigma_min": 0.11, "calls": 100, "singular_calls": 0}


def test_a_matrix_singular_at_every_call_has_no_exact_motion():
    monitor = {
        "near_singularity": True,
        "sigma_min": 0.0,
        "calls": 50,
        "singular_calls": 50,
        "singular_times_s": [0.0, 40.0],
    }
    assert "singular at every call, from t = 0" in why(_summary(monitor))


def test_a_matrix_that_comes_near_singular_names_the_first_time_and_the_threshold():
    monitor = {
        "near_singularity": True, "sigma_min": 9.6e-4, "calls": 500, "singular_calls": 3,
        "singular_times_s": [2.9, 2.87, 2.95], "damping": {"singular_threshold": 1e-3},
    }  # fmt: skip
    words = why(_summary(monitor))
    assert "comes within 0.001 of singular at t = 2.87 s" in words  # the earliest, not the first listed


def test_an_exact_motion_that_leaves_the_range_says_which_joint():
    words = why(_summary(REGULAR))
    assert "tracks the arc and its orientation exactly" in words and "joint 3 at 274.5 deg" in words
    # not exact (the path missed): no claim of exact tracking
    assert "exactly" not in why(_summary(REGULAR, path=0.2))
    assert why(_summary(REGULAR, use=0.9, met=True)).startswith("met")


def test_what_stopped_a_run():
    assert _stop({"status": BUDGET_STATUS}) == "wall-time budget"
    assert _stop({"status": -1}) == "integrator failed"


def test_a_conserved_spin_adds_its_proved_bound_to_the_reason():
    spin = {
        "joint": 7, "spin_rad_s": 0.0, "reference_turn_about_axis_rad": 0.8238, "reference_turn_rad": 3.065,
        "tolerance_rad": 0.001745, "least_turn_rad": 932.5, "least_mean_rate_rad_s": 23.31, "duration_s": 40.0,
    }  # fmt: skip
    words = why({**_summary(REGULAR), "spin_bound": spin})
    assert words.startswith(why(_summary(REGULAR)))
    assert "proved" in words and "at least 932.5 rad in 40 s" in words
