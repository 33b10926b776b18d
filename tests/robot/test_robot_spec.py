"""The picklable robot description and the per-thread robot cache."""

from __future__ import annotations

import pickle
import threading

import numpy as np

from fsjf.robot.robot_spec import RobotSpec, cached_robot


def test_create_normalizes():
    a = RobotSpec.create(base_mass_kg=100, base_inertia_kg_m2=[1.0, 2.0, 3.0], locked={7: 0, 4: -1.0})
    b = RobotSpec.create(
        base_mass_kg=100.0, base_inertia_kg_m2=np.diag([1.0, 2.0, 3.0]), locked={4: -1, 7: 0.0}
    )
    assert a == b and hash(a) == hash(b)
    assert a.locked == ((4, -1.0), (7, 0.0))
    np.testing.assert_array_equal(a.inertia_matrix_kg_m2, np.diag([1.0, 2.0, 3.0]))
    assert RobotSpec.create().inertia_matrix_kg_m2 is None
    assert pickle.loads(pickle.dumps(a)) == a


def test_with_base_and_with_locked_keep_the_rest():
    spec = RobotSpec.create(
        base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked={4: -1.0}, ee_frame="ee"
    )
    heavier = spec.with_base(1e3, 1e3 * np.eye(3))
    assert heavier.base_mass_kg == 1e3 and heavier.locked == spec.locked and heavier.ee_frame == "ee"
    relocked = spec.with_locked({7: 0.5})
    assert relocked.locked == ((7, 0.5),)
    assert (relocked.base_mass_kg, relocked.base_inertia_kg_m2) == (
        spec.base_mass_kg,
        spec.base_inertia_kg_m2,
    )


def test_cached_robot_once_per_thread_and_spec():
    spec = RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked={7: 0.0})
    robot = cached_robot(spec)
    assert (
        cached_robot(RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked={7: 0.0}))
        is robot
    )
    assert robot.base_mass_kg == 100.0 and 7 not in robot.joint_numbers
    other = []
    thread = threading.Thread(target=lambda: other.append(cached_robot(spec)))
    thread.start()
    thread.join()
    assert other[0] is not robot and other[0].data is not robot.data
