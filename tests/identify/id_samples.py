"""Samples for the identification tests: random states, random physical plants, and
zero-momentum motions (the base twist solved from ``h = 0`` with the plant's own model)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from conftest import random_state

from fsjf.robot.perturbation import PlantUncertainty, perturb_robot

#: Every body far from nominal, still physical (perturb_robot keeps the second moments >= 0).
WILD = PlantUncertainty(mass=0.9, inertia=0.9, centroid=2.0, rotation_rad=3.0)


def random_states(robot, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """``(qs (n, nq), vs (n, nv))``: random configurations (unit quaternions) and twists."""
    pairs = [random_state(robot, rng, position_scale=3.0) for _ in range(n)]
    return np.array([q for q, _ in pairs]), np.array([v for _, v in pairs])


def world_momentum(robot, q, v) -> np.ndarray:
    """(6,) Pinocchio's total momentum, angular part moved from the centre of mass to the world
    origin: ``[h_G.linear; h_G.angular + c_G x h_G.linear]``."""
    h = pin.computeCentroidalMomentum(robot.model, robot.data, q, v)
    return np.concatenate([h.linear, h.angular + np.cross(robot.data.com[0], h.linear)])


def zero_momentum_samples(plant, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """``(qs, vs)``: random configurations and joint rates, base twist (LOCAL frame) from
    ``A_G(q) v = 0`` (Pinocchio's centroidal map of ``plant``): the motions a system released
    from rest can have."""
    qs, vs = random_states(plant, n, rng)
    for q, v in zip(qs, vs, strict=True):
        ag = pin.computeCentroidalMap(plant.model, plant.data, q)
        v[:6] = -np.linalg.solve(ag[:, :6], ag[:, 6:] @ v[6:])
    return qs, vs


def plant_with_payload(robot, rng, payload_kg: float = 20.0, size_m: float = 0.3):
    """``robot`` with a payload (a box, perturb_robot's) at the ee, nothing else changed."""
    return perturb_robot(robot, PlantUncertainty(payload_kg=payload_kg, payload_size_m=size_m), rng)


def noisy(qs, vs, sigma: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """``(qs, vs)`` with Gaussian noise ``sigma`` [m, rad, m/s, rad/s] on every entry, the
    quaternions normalized again."""
    qn = qs + sigma * rng.normal(size=qs.shape)
    qn[:, 3:7] /= np.linalg.norm(qn[:, 3:7], axis=1)[:, None]
    return qn, vs + sigma * rng.normal(size=vs.shape)
