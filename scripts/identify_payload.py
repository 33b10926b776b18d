"""How well momentum identifies an unknown payload (issue 26): ``python scripts/identify_payload.py``

On pd-regulate's arm (SSRMS, joint 1 free-swinging) on the paper's light base (100 kg):

1. the excitation (:mod:`fsjf.identify.excitation`) is designed on the nominal model for the
   payload's body (the best-conditioned of the seeded candidates);
2. for each of ``--plants`` plants, the nominal arm carries a ``--payload-kg`` payload drawn
   as the robust study draws it (centroid within 0.5 m of the ee, a box of half-sides
   0.15-0.3 m, any orientation); the excitation runs on it under the physics (the failed
   joint free, the base floating), tracked through the nominal model;
3. each run is identified noise-free and with ``--noise`` on the joint angles [rad], the joint
   and base rates [rad/s, m/s] (seeded), and the payload's mass, centroid and inertia about
   its centroid are compared with the truth.

Prints a table per noise level, the worst errors and the median time of an identification
(telemetry, filter, regressor, whitening and fit; not the excitation run) with BLAS on one
thread, as a trial of a study runs it.  With ``--spread N``, the first plant's run is also
identified under N noise seeds: the spread of the mass estimate over them against the median
std that the identification reports (:mod:`fsjf.identify.covariance`), and against the std of
the formula for independent samples.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from fsjf.coupling.partition import Partition  # noqa: E402
from fsjf.identify.regressor import body_columns, payload_body  # noqa: E402
from fsjf.robot.perturbation import PlantUncertainty, payload_inertia, perturb_robot  # noqa: E402
from fsjf.scenarios import load_scenario  # noqa: E402
from fsjf.scenarios.runner import initial_configuration, scenario_robot  # noqa: E402
from fsjf.scenarios.studies.identification import (  # noqa: E402
    ExcitationSettings,
    IdentificationSettings,
    design_excitation,
    identify_run,
    run_excitation,
)

LIGHT_BASE = {"base_mass_kg": 100.0, "base_inertia_kg_m2": np.diag([100.0] * 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plants", type=int, default=5)
    parser.add_argument("--payload-kg", type=float, default=20.0)
    parser.add_argument("--noise", type=float, default=1e-4, help="angle [rad] and rate [rad/s, m/s] noise")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--spread", type=int, default=0, metavar="N", help="noise seeds for the std check")
    args = parser.parse_args()
    scenario = load_scenario("pd-regulate")
    robot = scenario_robot(scenario, None, None, LIGHT_BASE)
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    settings = ExcitationSettings()
    start = time.perf_counter()
    excitation, condition = design_excitation(
        robot, partition, q0, body_columns(robot, payload_body(robot)), settings
    )
    print(
        f"excitation: {settings.duration_s:g} s, {settings.harmonics} harmonics, rates <= "
        f"{settings.max_rate_rad_s:g} rad/s; condition number of the payload body's columns "
        f"{condition:.3g} (designed in {time.perf_counter() - start:.1f} s)"
    )
    uncertainty = PlantUncertainty(payload_kg=args.payload_kg)
    rows = {0.0: [], args.noise: []}
    for k in range(args.plants):
        rng = np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(k,)))
        plant = perturb_robot(robot, uncertainty, rng)
        truth = payload_inertia(
            uncertainty, np.random.default_rng(np.random.SeedSequence(args.seed, spawn_key=(k,)))
        )
        run = run_excitation(plant, partition, q0, excitation, robot, settings=settings)
        if k == 0 and args.spread > 1:
            spread(robot, run, truth.mass, args.noise, args.spread)
        peak_rate = float(np.abs(run.v[:, 6:]).max())
        for noise in rows:
            start = time.perf_counter()
            found = identify_run(
                robot,
                run,
                IdentificationSettings(angle_noise_rad=noise, rate_noise_rad_s=noise, seed=args.seed + k),
            )
            wall = time.perf_counter() - start
            p = found.payload
            inertia_err = (
                np.nan
                if p.inertia_kg_m2 is None
                else np.linalg.norm(p.inertia_kg_m2 - truth.inertia) / np.linalg.norm(truth.inertia)
            )
            rows[noise].append(
                (
                    k,
                    abs(p.mass_kg - truth.mass) / truth.mass,
                    p.mass_std_kg,
                    np.nan if p.centroid_ee_m is None else np.linalg.norm(p.centroid_ee_m - truth.lever),
                    inertia_err,
                    found.estimate.method,
                    wall,
                    peak_rate,
                )
            )
    for noise, table in rows.items():
        print(f"\nnoise {noise:g} (angles rad, rates rad/s and m/s):")
        print(
            "| plant | mass error | mass std [kg] | centroid error [mm] | inertia error (Frobenius) | fit | identify [s] | peak joint rate [rad/s] |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for k, dm, sm, dc, di, method, wall, rate in table:
            print(
                f"| {k} | {100 * dm:.3g} % | {sm:.3g} | {1e3 * dc:.3g} | {100 * di:.3g} % | {method} | {wall:.2f} | {rate:.3g} |"
            )
        worst = np.array([[r[1], r[3], r[4]] for r in table])
        print(
            f"worst: mass {100 * np.nanmax(worst[:, 0]):.3g} %, centroid {1e3 * np.nanmax(worst[:, 1]):.3g} mm, "
            f"inertia {100 * np.nanmax(worst[:, 2]):.3g} %; identification median "
            f"{statistics.median(r[6] for r in table):.3f} s (the first includes imports)"
        )


def spread(robot, run, mass_kg: float, noise: float, seeds: int) -> None:
    """The mass estimate's spread over ``seeds`` noise draws against its reported std."""
    import fsjf.identify.covariance as covariance

    lag = covariance.correlation_lag
    found = {}
    for label, rule in (("reported (Newey-West)", lag), ("independent samples", lambda rate, cutoff: None)):
        covariance.correlation_lag = rule
        try:
            found[label] = [
                identify_run(
                    robot, run, IdentificationSettings(angle_noise_rad=noise, rate_noise_rad_s=noise, seed=s)
                ).payload
                for s in range(seeds)
            ]
        finally:
            covariance.correlation_lag = lag
    masses = np.array([p.mass_kg for p in found["reported (Newey-West)"]])
    print(
        f"plant 0, noise {noise:g}, {seeds} seeds: mass {masses.mean():.5g} kg (truth {mass_kg:.5g}), "
        f"spread (std over the seeds) {masses.std(ddof=1):.3g} kg"
    )
    for label, payloads in found.items():
        std = statistics.median(p.mass_std_kg for p in payloads)
        print(f"  std {label}: median {std:.3g} kg, spread / std = {masses.std(ddof=1) / std:.2f}")


if __name__ == "__main__":
    main()
