"""A scenario's per-joint inputs meet the robot: units, ranges and overrides, before anything runs."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import ssrms_urdf_with_limits

from fsjf.cli import main
from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.robot.model import load_robot
from fsjf.scenarios.joint_inputs import (
    check_joint_inputs,
    initial_configuration,
    passive_targets_si,
    starts_as_shipped,
    with_overrides,
)
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import load_scenario, passive_target_of

DATA = Path(__file__).parents[1] / "data"
ARM4 = DATA / "arm4_prismatic.urdf"


@pytest.fixture(scope="module")
def arm4():
    return load_robot(ARM4)


@pytest.fixture(scope="module")
def narrow_urdf(tmp_path_factory):
    """SSRMS whose joint 2 is limited to [-175, 10] deg (the paper's q0 has it at -170 deg)."""
    return ssrms_urdf_with_limits(tmp_path_factory.mktemp("narrow"), 2, "position_limit_deg = [-175.0, 10.0]")


def test_overrides_change_the_failure_set_targets_and_start(ssrms):
    pd = load_scenario("pd-regulate")
    moved = with_overrides(pd, ssrms, passive=[2, 5])
    assert moved.passive == (2, 5) and passive_target_of(moved) == ((-30.0, -30.0), ("deg", "deg"))
    aimed = with_overrides(pd, ssrms, passive=[5], targets_deg=[-20.0])
    assert passive_target_of(aimed) == ((-20.0,), ("deg",))
    mapped = with_overrides(pd, ssrms, passive=[2, 5], targets={5: "-0.5 rad", 2: "10 deg"})
    assert passive_target_of(mapped)[0] == pytest.approx((10.0, math.degrees(-0.5)))
    started = with_overrides(pd, ssrms, q0_deg=[0.0, -170.0, 150.0, -60.0, 130.0, 170.0, 5.0])
    assert initial_configuration(ssrms, started)[-1] == pytest.approx(math.radians(5.0))
    assert starts_as_shipped(pd) and not starts_as_shipped(started)
    regulate = load_scenario("regulate-passive")  # joints 1 and 4 at -30 deg each
    assert passive_target_of(with_overrides(regulate, ssrms, passive=[3]))[0] == (-30.0,)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"passive": [0]}, "passive=0"),
        ({"passive": [8]}, "passive=8"),
        ({"passive": [2, 2]}, "each joint once"),
        ({"passive": []}, "at least one passive joint"),
        ({"passive": "two"}, "joint numbers"),
        ({"passive": "25"}, "passive='25' is not allowed: expected joint numbers"),  # not joints 2 and 5
        ({"passive": [2.7]}, "joint numbers"),  # not joint 2
        ({"targets_deg": [1.0, 2.0]}, "1 values, one for each of joints [1]"),
        ({"targets_deg": ["x"]}, "finite numbers [deg]"),
        ({"targets": ["30"]}, "with its unit"),
        (
            {"targets": ["30 deg"], "targets_deg": [30.0]},
            "targets_deg=[30.0] is not allowed: expected not together",
        ),
        ({"q0_deg": [0.0] * 6}, "7 values"),
        ({"targets": {2: "1 deg"}}, "one value for each of joints [1]"),
    ],
)
def test_bad_overrides_are_one_line_errors_naming_the_argument(ssrms, kwargs, needle):
    with pytest.raises((InvalidArgumentError, JointNumberError)) as info:
        with_overrides(load_scenario("pd-regulate"), ssrms, **kwargs)
    assert needle in str(info.value) and "\n" not in str(info.value)


def test_mixed_targets_do_not_move_to_other_joints(ssrms):
    mixed = dataclasses.replace(
        load_scenario("regulate-passive"),
        plan={**load_scenario("regulate-passive").plan, "passive_target": (-30.0, 10.0)},
    )
    with pytest.raises(InvalidArgumentError, match=r"belong to joints \[1, 4\]"):
        with_overrides(mixed, ssrms, passive=[2])


def test_a_prismatic_joint_takes_metres_and_refuses_degrees(arm4):
    pd = load_scenario("pd-regulate")
    slider = with_overrides(pd, arm4, passive=[3], targets=["0.1 m"])
    assert slider.q0 == (0.0,) * 4 and slider.q0_units == (
        "deg",
        "deg",
        "m",
        "deg",
    )  # another arm starts at zero
    assert passive_targets_si(arm4, slider) == pytest.approx([0.1])
    with pytest.raises(InvalidArgumentError, match="joint 3 is prismatic, so give its target in m"):
        with_overrides(pd, arm4, passive=[3], targets_deg=[10.0])
    with pytest.raises(InvalidArgumentError, match=r"passive target of joint 3='10 deg'"):
        check_joint_inputs(arm4, with_overrides(pd, arm4, passive=[3], targets=["10 deg"]))
    with pytest.raises(InvalidArgumentError, match="joint 3 is prismatic"):
        with_overrides(pd, arm4, passive=[3], targets=["0.1 m"], q0_deg=[0.0] * 4)


def test_values_outside_a_joints_own_range_are_refused_before_anything_runs(arm4, narrow_urdf):
    pd = load_scenario("pd-regulate")
    with pytest.raises(
        InvalidArgumentError, match=r"passive target of joint 3='0.4 m'.*range \[-0.3, 0.3\] m"
    ):
        check_joint_inputs(arm4, with_overrides(pd, arm4, passive=[3], targets=["0.4 m"]))
    narrow = load_robot(narrow_urdf)
    with pytest.raises(
        InvalidArgumentError, match=r"passive target of joint 2='20 deg'.*range \[-175, 10\] deg"
    ):
        check_joint_inputs(narrow, with_overrides(pd, narrow, passive=[2], targets_deg=[20.0]))
    start = with_overrides(pd, narrow, q0_deg=[-50.0, -179.0, 150.0, -60.0, 130.0, 170.0, 0.0])
    with pytest.raises(InvalidArgumentError, match=r"initial value of joint 2='-179 deg'"):
        check_joint_inputs(narrow, start)


def test_the_cli_refuses_out_of_range_inputs_with_exit_2_and_writes_nothing(narrow_urdf, tmp_path, capsys):
    out = tmp_path / "never"
    argv = ["run", "pd-regulate", "--robot", str(narrow_urdf), "--passive", "2", "--target-deg", "20"]
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "joint 2" in err and "[-175, 10] deg" in err and "20 deg" in err
    assert main(["run", "pd-regulate", "--q-deg", "0,0,0,0,0,0,400", "--out", str(out)]) == 2
    assert "initial value of joint 7='400 deg'" in capsys.readouterr().err
    assert main(["run", "pd-regulate", "--robot", str(ARM4), "--passive", "3", "--target-deg", "10",
                 "--out", str(out)]) == 2  # fmt: skip
    assert "--target-deg" in capsys.readouterr().err and not out.exists()


def test_the_api_runs_another_failure_set_like_the_cli(ssrms):
    short = dataclasses.replace(load_scenario("pd-regulate"), duration_s=1.0)
    run = run_scenario(
        short, passive=(2, 5), targets_deg=[-170.0, 130.0], q0_deg=[-50, -170, 150, -60, 130, 170, 0]
    )
    s = run.summary
    assert s["passive_joints"] == [2, 5] and [r["target"] for r in s["passive"]] == [-170.0, 130.0]
    assert [r["final"] for r in s["passive"]] == pytest.approx(
        np.degrees(run.physics.q[-1, [8, 11]]), abs=1e-12
    )
    assert s["title"].endswith("joints 2 and 5 passive")
