"""How well momentum identifies a whole uncertain arm (issue 26): ``python scripts/identify_arm.py``

On pd-regulate's arm (SSRMS, joint 1 free-swinging) on the paper's light base (100 kg):
``--plants`` plants with every body perturbed by ``--uncertainty`` (mass, second moments,
centroid, axes, as ``fsjf robust --mass-uncertainty``) and a ``--payload-kg`` payload; the
excitation (designed on the nominal model for every column but the base's mass) runs on each;
every parameter but the base's mass (told) is identified by the truncated step of
:mod:`fsjf.identify.combinations`, at each noise level and each truncation ``rcond``.

Printed per plant: the relative error of the joint-space block of ``M^-1`` (the largest over
the run's samples, every 100th) of the identified model against the plant's, and the nominal
model's; and the passive gain error ``|G - 1|`` at q0 (what the SMC design calls eps).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from fsjf.coupling.partition import Partition  # noqa: E402
from fsjf.identify.combinations import estimate_combinations  # noqa: E402
from fsjf.identify.regressor import parameter_vector, stacked_regressor, with_parameters  # noqa: E402
from fsjf.motion.passive_pd import active_for_passive_acceleration  # noqa: E402
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot  # noqa: E402
from fsjf.scenarios import load_scenario  # noqa: E402
from fsjf.scenarios.runner import initial_configuration, scenario_robot  # noqa: E402
from fsjf.scenarios.studies.identification import (  # noqa: E402
    ExcitationSettings,
    design_excitation,
    momentum_samples,
    run_excitation,
    smoothed,
    whitened,
)

LIGHT_BASE = {"base_mass_kg": 100.0, "base_inertia_kg_m2": np.diag([100.0] * 3)}


def joint_inverse_error(model, plant_model, qs) -> float:
    """Largest relative Frobenius error of the joint block of M^-1 over ``qs``."""
    worst = 0.0
    for q in qs:
        a, b = (pin.crba(m, m.createData(), q) for m in (model, plant_model))
        a, b = (np.triu(x) + np.triu(x, 1).T for x in (a, b))
        ia, ib = np.linalg.inv(a)[6:, 6:], np.linalg.inv(b)[6:, 6:]
        worst = max(worst, float(np.linalg.norm(ia - ib) / np.linalg.norm(ib)))
    return worst


def gain_error(model_robot, plant, partition, q0) -> float:
    """|G - 1| at (q0, v = 0): the plant's passive acceleration per unit commanded through the model."""
    unit = np.full(len(partition.passive), 1e-2)
    v0 = np.zeros(plant.nv)
    _, tau = active_for_passive_acceleration(
        model_robot, partition, "exact", None, 0.0, q0, v0, lambda t, q, v: unit
    )
    applied = np.zeros(plant.nv)
    applied[partition.active_indices] = tau
    got = pin.aba(plant.model, plant.data, q0, v0, applied)[partition.passive_indices]
    return float(np.max(np.abs(got / unit - 1.0)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plants", type=int, default=3)
    parser.add_argument("--uncertainty", type=float, default=0.2)
    parser.add_argument("--payload-kg", type=float, default=20.0)
    parser.add_argument("--noise", type=float, nargs="+", default=[0.0, 1e-5, 1e-4])
    parser.add_argument("--rcond", type=float, nargs="+", default=[1e-10, 1e-6, 1e-4])
    args = parser.parse_args()
    scenario = load_scenario("pd-regulate")
    robot = scenario_robot(scenario, None, None, LIGHT_BASE)
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    nominal = parameter_vector(robot)
    unknown = np.arange(1, nominal.size)
    settings = ExcitationSettings()
    excitation, condition = design_excitation(robot, partition, q0, unknown, settings)
    print(
        f"excitation {settings.duration_s:g} s; condition number of all columns but the base mass {condition:.3g}"
    )
    print(
        "| plant | noise | rcond | rank kept | joint M^-1 error: identified | nominal | gain error: identified | nominal |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for k in range(args.plants):
        uncertainty = PlantUncertainty.relative(args.uncertainty, payload_kg=args.payload_kg)
        plant = perturb_robot(robot, uncertainty, np.random.default_rng(k))
        run = run_excitation(plant, partition, q0, excitation, robot, settings=settings)
        prior = nominal.copy()
        prior[0] = plant.model.inertias[1].mass
        for noise in args.noise:
            t, qs, vs = momentum_samples(
                run, rate_hz=100.0, angle_noise_rad=noise, rate_noise_rad_s=noise, seed=k
            )
            if noise:
                t, qs, vs = smoothed(t, qs, vs, cutoff_hz=1.0)
            y = whitened(robot, qs, stacked_regressor(robot, qs, vs))
            for rcond in args.rcond:
                found = estimate_combinations(robot, y, prior, unknown, rcond=rcond)
                model = with_parameters(robot, found.estimate, physical=False)
                err_id = joint_inverse_error(model.model, plant.model, qs[::100])
                err_nom = joint_inverse_error(robot.model, plant.model, qs[::100])
                g_id = gain_error(model, plant, partition, q0)
                print(
                    f"| {k} | {noise:g} | {rcond:g} | {found.rank} | {100 * err_id:.3g} % | {100 * err_nom:.3g} % | "
                    f"{g_id:.3g} | {gain_error(robot, plant, partition, q0):.3g} |"
                )


if __name__ == "__main__":
    main()
