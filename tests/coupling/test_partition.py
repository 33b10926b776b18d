"""Partitions: validation, index arrays, and blocks that reassemble to M, c and H."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import mass_matrix, random_state

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, JointNumberError, PartitionError, ShapeError
from fsjf.robot.model import load_robot


def test_defaults_and_indices():
    p = Partition.create(7, passive=[4, 1])
    assert p.passive == (1, 4) and p.active == (2, 3, 5, 6, 7) and p.locked == ()
    np.testing.assert_array_equal(p.passive_indices, [6, 9])
    np.testing.assert_array_equal(p.active_indices, [7, 8, 10, 11, 12])
    q = Partition.create(7, passive=[1], locked=[4, 7])
    assert q.active == (2, 3, 5, 6) and q.nv == 11
    np.testing.assert_array_equal(q.active_indices, [7, 8, 9, 10])


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"passive": [8]}, JointNumberError, r"8.*1\.\.7"),
        ({"passive": [0]}, JointNumberError, r"1\.\.7"),
        (
            {"passive": [1], "active": [1, 2, 3, 4, 5, 6, 7]},
            PartitionError,
            "both active and passive",
        ),
        ({"passive": [1], "locked": [1]}, PartitionError, "both passive and locked"),
        ({"passive": [1], "active": [2, 3]}, PartitionError, "in no set"),
        ({"passive": [1, 2, 3, 4, 5, 6, 7]}, PartitionError, "no active joint"),
        ({"passive": [1, 1]}, PartitionError, "twice"),
        (
            {"passive": [1], "active": [2, 3, 5, 6], "locked": [4, 7, 3]},
            PartitionError,
            "active and locked",
        ),
    ],
)
def test_invalid_partitions(kwargs, error, match):
    with pytest.raises(error, match=match):
        Partition.create(7, **kwargs)


def test_blocks_reassemble(ssrms_light, rng):
    robot = ssrms_light
    for passive in ([1], [1, 4], [2, 3, 6]):
        part = Partition.for_robot(robot, passive)
        q, v = random_state(robot, rng)
        m = mass_matrix(robot, q)
        c = pin.nonLinearEffects(robot.model, robot.data, q, v)
        h = m[:6, :]
        blocks = part.split_mass(m)
        np.testing.assert_array_equal(part.assemble_mass(blocks), m)
        np.testing.assert_array_equal(part.assemble_bias(part.split_bias(c)), c)
        np.testing.assert_array_equal(part.assemble_columns(part.split_columns(h)), h)
        # eq 25: the blocks are where the paper says
        k = robot.v_index(passive[0])
        np.testing.assert_array_equal(blocks.PP[0, 0], m[k, k])
        b, pas = np.arange(6), part.passive_indices
        np.testing.assert_array_equal(blocks.bP, m[np.ix_(b, pas)])
        np.testing.assert_array_equal(blocks.Pb, m[np.ix_(pas, b)])
        np.testing.assert_array_equal(blocks.bb, m[:6, :6])
        # the blocks reproduce M v row by row (base rows = momentum)
        vb, vp, va = v[:6], v[part.passive_indices], v[part.active_indices]
        np.testing.assert_allclose(
            blocks.bb @ vb + blocks.bP @ vp + blocks.bA @ va, m[:6] @ v, rtol=1e-13, atol=1e-10
        )


def test_partition_with_locked_robot(rng):
    robot = load_robot(base_mass_kg=100, base_inertia_kg_m2=[100] * 3, locked={4: 0.1, 7: 0.2})
    part = Partition.for_robot(robot, [1])
    part.check_robot(robot)
    assert part.nv == robot.nv == 11
    assert [robot.v_index(k) for k in part.active] == part.active_indices.tolist()
    with pytest.raises(PartitionError, match="locks joints"):
        Partition.create(7, [1]).check_robot(robot)
    with pytest.raises(ShapeError):
        part.split_mass(np.zeros((13, 13)))


def test_one_joint_number_is_a_set_of_one_and_other_types_are_named(ssrms):
    assert Partition.for_robot(ssrms, passive=4).passive == (4,)
    assert Partition.for_robot(ssrms, passive=4).active == (1, 2, 3, 5, 6, 7)
    for bad in ("4", 4.0, {4: 1}):
        with pytest.raises(InvalidArgumentError, match="passive"):
            Partition.for_robot(ssrms, passive=bad)
