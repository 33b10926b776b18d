"""`fsjf robust`: bad input exits 2 with one line; a short study writes its files."""

from __future__ import annotations

import json

import pytest

from fsjf.cli.main import main
from fsjf.fileio import MANIFEST
from fsjf.scenarios.spec import scenario_dir
from fsjf.scenarios.studies.robust_report import markdown_table, write_report

SHORT = (
    scenario_dir().joinpath("pd-regulate.toml").read_text().replace("duration_s = 40.0", "duration_s = 1.0")
)


@pytest.fixture
def short_scenario(tmp_path):
    path = tmp_path / "short-pd.toml"
    path.write_text(SHORT)
    return path


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--mass-uncertainty", "-0.1"),
        ("--mass-uncertainty", "1"),
        ("--trials", "0"),
        ("--payload-kg", "-1"),
        ("--controller", "pd,lqr"),
        ("--controller", "task-pd,task-lqr"),
        ("--disturbance-Nm", "nan"),
    ],
)
def test_bad_input_one_line_exit_2(short_scenario, tmp_path, capsys, option, value):
    code = main(["robust", str(short_scenario), option, value, "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and option in err[0] and value.split(",")[-1] in err[0]
    assert not (tmp_path / "o").exists()


def test_plan_scenario_refused(tmp_path, capsys):
    assert main(["robust", "track-ee", "--trials", "1", "--out", str(tmp_path / "o")]) == 2
    assert "kind" in capsys.readouterr().err


def test_task_controller_on_a_pd_scenario_refused(short_scenario, tmp_path, capsys):
    code = main(["robust", str(short_scenario), "--controller", "task-pd", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "task-pd" in err[0] and "kind" in err[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.slow  # a CLI study of both controllers with its files: ~6 s; make test-slow (and .ci/run)
def test_short_study_reports_and_warns(short_scenario, tmp_path, capsys):
    """1 s is too short to settle: the study completes (exit 0), writes its files and warns
    once per controller below 100 %, and once for smc's trials outside its phi/lambda."""
    out = tmp_path / "o"
    argv = [
        "robust",
        str(short_scenario),
        "--trials",
        "2",
        "--mass-uncertainty",
        "0.2",
        "--payload-kg",
        "20",
        "--disturbance-Nm",
        "0.5",
        "--base-mass",
        "100",
        "--base-inertia",
        "100,100,100",
        "--jobs",
        "1",
        "--out",
        str(out),
        "--json",
        "--quiet",
    ]
    assert main(argv) == 0
    captured = capsys.readouterr()
    payload = json.loads(captured.out)
    assert set(payload["controllers"]) == {"pd", "smc"}
    assert payload["controllers"]["pd"]["success_rate"] == 0.0
    warnings = [line for line in captured.err.splitlines() if "met the target in" in line]
    assert len(warnings) == 2 and "0 of 2 trials" in warnings[0]
    assert {p.name for p in out.iterdir()} == {"robust.json", "robust.md", "robust.png", MANIFEST}
    saved = json.loads((out / "robust.json").read_text())
    # 1 s is too short for smc to reach its layer: every completed smc trial ends outside phi/lambda
    bound = saved["smc_design"]["nominal_boundary_layer_error_deg"]
    outside = [
        t
        for t in saved["trial_results"]
        if t["controller"] == "smc" and t["completed"] and t["final_error_deg"] > bound
    ]
    assert saved["controllers"]["smc"]["trials_outside_nominal_bound"] == len(outside) > 0
    assert "trials_outside_nominal_bound" not in saved["controllers"]["pd"]  # no bound of its own
    [line] = [line for line in captured.err.splitlines() if "boundary-layer" in line]
    assert line.startswith("fsjf robust: warning: smc:") and f"{len(outside)} of 2 completed" in line
    (out / "notes.md").write_text("mine")  # a re-write keeps the user's file, replaces fsjf's
    (out / "robust.md").write_text("stale")
    write_report(saved, out)
    assert (out / "notes.md").read_text() == "mine"
    assert (out / "robust.md").read_text() == markdown_table(saved)
    assert len(saved["trial_results"]) == 4 and saved["uncertainty"]["payload_kg"] == 20.0
    assert saved["base"] == {
        "base_mass_kg": 100.0,
        "base_inertia_kg_m2": [[100.0, 0, 0], [0, 100.0, 0], [0, 0, 100.0]],
    }


def test_stdout_states_the_study_conditions(short_scenario, tmp_path, capsys):
    """What was perturbed is on stdout, in robust.md and in robust.png's title, in the same
    words: mass uncertainty, payload, disturbance, base, trials, seed, scenario, controllers and
    fsjf version (today only robust.json holds them)."""
    import fsjf

    out = tmp_path / "o"
    argv = ["robust", str(short_scenario), "--controller", "pd,smc", "--trials", "1", "--seed", "5"]
    argv += ["--mass-uncertainty", "0.15", "--payload-kg", "35", "--disturbance-Nm", "0.25"]
    argv += ["--base", "paper-light", "--jobs", "1", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    stdout = capsys.readouterr().out
    assert stdout == (out / "robust.md").read_text()
    for stated in (
        "Scenario pd-regulate (kind pd, 1 s,",
        "controllers pd, smc",
        f"fsjf {fsjf.__version__}",
        "1 per controller, seed 5",
        "mass uncertainty 0.15",
        "payload 35 kg",
        "base force 0.25 N, base moment 0.25 N m, joint torques 0.25 N m",
        "m_0 100 kg, I_0 diag(100, 100, 100) kg m^2 (--base override)",
    ):
        assert stated in stdout, stated
    from fsjf.scenarios.studies.robust_report import error_plot, study_conditions

    saved = json.loads((out / "robust.json").read_text())
    conditions = study_conditions(saved)
    assert all(line in stdout for line in conditions)
    title = error_plot(saved).get_suptitle()
    assert title.split() == " ".join(conditions).split()
