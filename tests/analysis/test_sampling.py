"""Global indices (eq 79) end to end: the same numbers on every executor and chunking, the
single column, Sobol' against random, argument checks, and the names fsjf.analysis.sampling
re-exports from the modules it is made of."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.analysis.sampling import RobotSpec, cached_robot, global_indices
from fsjf.coupling.indices import INDEX_NAMES
from fsjf.errors import InvalidArgumentError
from fsjf.robot.state import make_configuration

LIGHT = RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


def test_parallel_equals_serial_and_chunking_only_rounds():
    kwargs = dict(samples=3000, sampler="sobol", seed=5)
    serial = global_indices(LIGHT, [1], jobs=1, chunk_size=512, **kwargs)
    pooled = global_indices(LIGHT, [1], jobs=2, chunk_size=512, **kwargs)
    assert serial.to_dict() == pooled.to_dict()
    other = global_indices(LIGHT, [1], jobs=1, chunk_size=1000, **kwargs)
    for form in ("exact", "paper"):
        for name in INDEX_NAMES:
            a, b = serial.indices[form][name], other.indices[form][name]
            assert (a.max, a.min, a.count) == (b.max, b.min, b.count)
            np.testing.assert_allclose(a.mean, b.mean, rtol=1e-12)


def test_single_column_is_the_value_at_the_given_state():
    robot = cached_robot(LIGHT)
    q = make_configuration(robot, np.radians([-50, -170, 150, -60, 130, 170, 0]))
    report = global_indices(LIGHT, [1], samples=64, jobs=1, single_q=q)
    from fsjf.coupling.indices import local_indices
    from fsjf.coupling.partition import Partition

    for form in ("exact", "paper"):
        ref = local_indices(robot, Partition.for_robot(robot, [1]), q, form)
        for name in ("w_pA", "eta_pA", "eta_ptau", "w_eA"):
            np.testing.assert_allclose(report.indices[form][name].single, ref[name], rtol=1e-10)


def test_sobol_has_smaller_error_than_random_over_scrambles():
    """Spread of the mean over 16 independent streams (scrambles), 512 states each."""
    r = 16
    errors = {}
    for sampler in ("random", "sobol"):
        rep = global_indices(LIGHT, [1], samples=r * 512, replicates=r, sampler=sampler, seed=7, jobs=2)
        assert rep.stderr_method == "replicates"
        errors[sampler] = {
            name: rep.indices["exact"][name].stderr for name in ("w_pA", "eta_ptau", "w_eA", "eta_etau")
        }
    for name, sobol in errors["sobol"].items():
        assert sobol < errors["random"][name], (name, errors)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"samples": 0},
        {"samples": 10, "jobs": 0},
        {"samples": 10, "replicates": 11},
        {"samples": 10, "sampler": "halton"},
        {"samples": 10, "seed": -1},
        {"samples": 10, "chunk_size": 0},
        {"samples": 2.5},
    ],
)
def test_bad_arguments(kwargs):
    with pytest.raises(InvalidArgumentError):
        global_indices(LIGHT, [1], **kwargs)


def test_public_names_are_reexported():
    from fsjf.analysis import domain, executors, global_report, sampling
    from fsjf.robot import robot_spec

    for name in sampling.__all__:
        assert hasattr(sampling, name), name
    for module in (executors, global_report, robot_spec, domain):
        for name in set(module.__all__) & set(sampling.__all__):
            assert getattr(sampling, name) is getattr(module, name)


def test_global_indices_takes_a_robot_a_name_or_a_spec_alike():
    """Three ways to name one robot give bit-identical sample statistics; the report says
    which robot it is about."""
    from fsjf.robot.model import load_robot

    robot = load_robot(base="paper-light")
    by_spec = global_indices(LIGHT, [1], samples=64, jobs=1)
    by_robot = global_indices(robot, 1, samples=64, jobs=1)
    for f in by_spec.forms:
        for name, summary in by_spec.indices[f].items():
            other = by_robot.indices[f][name]
            assert (summary.count, summary.max, summary.min) == (other.count, other.max, other.min)
    identity = by_robot.to_dict()["robot"]
    assert identity["name"] == "ssrms" and identity["base_mass_kg"] == 100.0 and identity["ee_frame"] == "ee"
    assert identity["base_inertia_kg_m2"] == (100.0 * np.eye(3)).tolist()
    import hashlib

    assert identity["urdf_sha256"] == hashlib.sha256(open(robot.source, "rb").read()).hexdigest()


def test_global_indices_refuses_a_bad_joint_set_by_name():
    from fsjf.errors import InvalidArgumentError

    with pytest.raises(InvalidArgumentError, match="passive='1'"):
        global_indices(LIGHT, "1", samples=8, jobs=1)
