"""Joints that conserve their generalized momentum at every state, by symmetry."""

from __future__ import annotations

import numpy as np

from fsjf.coupling.conservation import momentum_conservation
from fsjf.coupling.partition import Partition
from fsjf.coupling.structural_conservation import structurally_conserving
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration


def test_structurally_conserving():
    iso = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])
    assert [k for k in iso.joint_numbers if structurally_conserving(iso, k)] == [1, 7]
    axisymmetric = load_robot(
        base_mass_kg=1e6, base_inertia_kg_m2=[1e6, 1e6, 1.5e6]
    )  # symmetric about joint 1's z
    assert structurally_conserving(axisymmetric, 1)
    skew = load_robot(base_mass_kg=1e6, base_inertia_kg_m2=[1e6, 2e6, 1e6])
    assert not structurally_conserving(skew, 1)
    locked = load_robot(locked={1: 0.2, 7: 0.1})  # joints 2 and 6 become first and last
    assert not any(structurally_conserving(locked, k) for k in locked.joint_numbers)


def test_structurally_conserving_joints_pass_the_state_test():
    """Two routes: the symmetry argument and the per-state residual (finite differences)."""
    iso = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])
    rng = np.random.default_rng(13)
    partition = Partition.for_robot(iso, [1, 7])
    for _ in range(5):
        q = make_configuration(
            iso, rng.uniform(-np.pi, np.pi, 7), rng.uniform(-1, 1, 3), rng.uniform(-0.3, 0.3, 3)
        )
        assert momentum_conservation(iso, partition, q).all_conserving
