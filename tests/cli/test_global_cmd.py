"""``fsjf global``, ``fsjf sweep-mass`` and ``fsjf select-active`` through ``fsjf.cli.main``."""

from __future__ import annotations

import argparse
import json
import os

import pytest
from conftest import ssrms_urdf_with_limits

from fsjf.cli import main
from fsjf.cli.global_cmd import executor_from_args
from fsjf.coupling.indices import INDEX_NAMES

FAST = ["--samples", "128", "--jobs", "1"]


def run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_global_json_layout(capsys):
    code, out, err = run(capsys, ["global", *FAST, "--json", "--quiet"])
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["samples"] == 128
    assert set(data["indices"]) == {"exact", "paper"}
    for form in ("exact", "paper"):
        assert list(data["indices"][form]) == list(INDEX_NAMES)
        for entry in data["indices"][form].values():
            assert {"single", "max", "min", "global", "stderr", "count"} <= set(entry)
            assert entry["min"] <= entry["global"] <= entry["max"]


def test_global_exact_first_order_null_where_none_exists(capsys):
    code, out, _ = run(capsys, ["global", *FAST, "--passive", "1,4", "--json", "--quiet"])
    assert code == 0
    exact = json.loads(out)["indices"]["exact"]
    assert exact["w_pA"]["count"] == 0 and exact["w_pA"]["global"] is None
    assert exact["w_pA"]["single"] is None
    assert exact["eta_pA"]["count"] == 128


def test_global_lock_uses_q_deg_angles(capsys):
    code, out, _ = run(capsys, ["global", *FAST, "--lock", "4,7", "--json", "--quiet"])
    data = json.loads(out)
    assert code == 0 and data["locked"] == [4, 7] and data["active"] == [2, 3, 5, 6]


def test_progress_bar_goes_to_stderr_and_quiet_silences_it(capsys, monkeypatch):
    code, out, err = run(capsys, ["global", *FAST, "--json"])
    assert code == 0 and err == ""  # stderr is not a terminal: no bar (tests/cli/test_progress.py)
    monkeypatch.setattr("fsjf.cli.progress.stderr_is_terminal", lambda: True)
    code, out, err = run(capsys, ["global", *FAST, "--json"])
    assert code == 0 and "state" in err
    json.loads(out)  # stdout is pure JSON
    code, out, err = run(capsys, ["global", *FAST])
    assert code == 0 and "w_pA" in out and "[exact form]" in out


@pytest.mark.parametrize(
    "extra, option",
    [
        (["--samples", "0"], "--samples"),
        (["--jobs", "0"], "--jobs"),
        (["--joint-range-deg", "10,-10"], "--joint-range-deg"),
        (["--base-position-bound-m", "1,-1"], "--base-position-bound-m"),
        (["--base-attitude-bound-deg", "20,-20"], "--base-attitude-bound-deg"),
        (["--base-position-bound-m", "-1"], "--base-position-bound-m"),
        (["--sampler", "halton"], "--sampler"),
        (["--replicates", "0"], "--replicates"),
        (["--seed", "-3"], "--seed"),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, extra, option):
    code, out, err = run(capsys, ["global", "--quiet", *extra])
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and option in err


def test_sweep_mass_png_and_json(capsys, tmp_path):
    png = tmp_path / "fig11.png"
    code, out, _ = run(
        capsys, ["sweep-mass", *FAST, "--masses", "1e3,1e6", "--png", str(png), "--json", "--quiet"]
    )
    assert code == 0 and png.read_bytes()[:4] == b"\x89PNG"
    data = json.loads(out)
    assert [row["m_c_kg"] for row in data["rows"]] == [1e3, 1e6]
    assert "Fig 11" in data["quantity"]


def test_sweep_mass_bad_input(capsys, tmp_path):
    code, _, err = run(capsys, ["sweep-mass", *FAST, "--png", str(tmp_path / "no" / "f.png"), "--quiet"])
    assert code == 2 and "existing directory" in err
    code, _, err = run(capsys, ["sweep-mass", *FAST, "--masses", "1e3,0", "--quiet"])
    assert code == 2 and "--masses" in err


def test_select_active_table_and_json(capsys):
    argv = ["select-active", "--samples", "64", "--jobs", "1", "--task-dim", "5", "--quiet"]
    code, out, _ = run(capsys, [*argv, "--json"])
    assert code == 0
    data = json.loads(out)
    assert len(data["candidates"]) == 7  # lock nothing, or one of the 6 healthy joints
    assert all(c["n_active"] >= 5 for c in data["candidates"])
    code, out, _ = run(capsys, argv)
    assert code == 0 and "eta_ptau^g" in out
    code, _, err = run(capsys, [*argv, "--rank-by", "nope"])
    assert code == 2 and "--rank-by" in err
    code, _, err = run(capsys, ["select-active", "--task-dim", "7", "--quiet"])
    assert code == 2 and "--task-dim" in err


def test_global_reports_the_domain_used_and_stays_inside_it(capsys, tmp_path):
    """A URDF whose joint 2 may move within [-10, 10] deg: the reported domain is that range
    and every reported extreme state lies inside it; --ignore-limits samples as asked."""
    urdf = ssrms_urdf_with_limits(tmp_path, 2, "position_limit_deg = [-10.0, 10.0]")
    capsys.readouterr()
    common = ["global", "--robot", str(urdf), "--passive", "2", "--samples", "256", "--jobs", "1", "--quiet"]
    assert main([*common, "--json", "--joint-range-deg", "-90,90"]) == 0
    payload = json.loads(capsys.readouterr().out)
    joints = payload["domain"]["joints"]
    assert joints[1]["min_deg"] == pytest.approx(-10.0) and joints[1]["max_deg"] == pytest.approx(10.0)
    assert joints[1]["source"] == "requested, clipped to limits"
    assert joints[0]["min_deg"] == -90.0 and joints[0]["source"] == "requested"
    states = [
        s[key]
        for form in payload["indices"].values()
        for s in form.values()
        for key in ("max_state", "min_state")
        if s[key] is not None
    ]
    assert states
    for state in states:
        assert -10.0 <= state["joint_angles_deg"][1] <= 10.0
        assert -90.0 <= state["joint_angles_deg"][0] <= 90.0
    assert main([*common, "--json", "--ignore-limits"]) == 0
    joints = json.loads(capsys.readouterr().out)["domain"]["joints"]
    assert [(j["min_deg"], j["max_deg"], j["source"]) for j in joints] == [(-180.0, 180.0, "default")] * 7
    code, out, err = run(capsys, [*common, "--joint-range-deg", "20,30"])
    assert code == 2 and out == "" and err.count("\n") == 1 and "joint 2 range" in err


def test_scheduler_local_starts_a_local_cluster_and_closes_it():
    """``--scheduler local`` (``fsjf global``, ``fsjf atlas``, ...): a Dask LocalCluster of
    --jobs worker processes, one thread each, closed afterwards."""
    distributed = pytest.importorskip("distributed")

    with executor_from_args(argparse.Namespace(jobs="2", scheduler="local")) as where:
        client = distributed.default_client()
        assert where["jobs"] is None and sorted(client.nthreads().values()) == [1, 1]
        assert os.getpid() not in set(client.run(os.getpid).values())  # worker processes
        assert where["executor"].submit(pow, 2, 10).result() == 1024
    assert client.status == "closed"
