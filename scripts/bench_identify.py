"""Speed and accuracy of payload identification (issue 26): ``python scripts/bench_identify.py``

Data: ``--seconds`` (default 15) at ``--rate-hz`` (default 100) of zero-momentum samples of SSRMS
on the paper's light base (100 kg, diag(100) kg m^2) carrying a ``--payload-kg`` (default 20)
box: random joint angles and rates, the base twist solved from ``A_G(q) v = 0`` with the
plant's own model (the cost is per sample, whatever the motion).  Timed, ``--repeat`` times
(default 7) in this one process with BLAS on one thread, median [s] printed:

1. ``payload``: :func:`fsjf.identify.stacked_regressor` + :func:`fsjf.identify.estimate_parameters`
   of the payload's body (least squares; the data are noise-free);
2. ``all bodies``: the regressor + :func:`fsjf.identify.identifiable_parameters` of all P
   columns (rank, base parameters: every link at once is not identifiable) + the joint fit of
   the base and the payload's body (20 unknowns);
3. ``constrained``: a 1 kg, 5 cm payload under 0.05 rad/s rate noise, where least squares
   leaves the physical set: the regressor + the constrained fit.

Then the payload's errors (mass, centroid, inertia about the centroid), noise-free and with
``--noise`` (default 1e-4) Gaussian noise on every entry of q and v.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from fsjf.identify import (  # noqa: E402
    body_columns,
    estimate_parameters,
    identifiable_parameters,
    parameter_vector,
    payload_body,
    payload_from_estimate,
    stacked_regressor,
)
from fsjf.robot.model import load_robot  # noqa: E402
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot  # noqa: E402


def samples(plant, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """``(qs (n, nq), vs (n, nv))``: random angles and rates, zero total momentum."""
    qs = np.zeros((n, plant.nq))
    qs[:, :3] = rng.uniform(-1.0, 1.0, (n, 3))
    quat = rng.normal(size=(n, 4))
    qs[:, 3:7] = quat / np.linalg.norm(quat, axis=1)[:, None]
    qs[:, 7:] = rng.uniform(-np.pi, np.pi, (n, plant.nq - 7))
    vs = rng.normal(scale=0.1, size=(n, plant.nv))
    for q, v in zip(qs, vs, strict=True):
        ag = pin.computeCentroidalMap(plant.model, plant.data, q)
        v[:6] = -np.linalg.solve(ag[:, :6], ag[:, 6:] @ v[6:])
    return qs, vs


def timed(fn, repeat: int) -> float:
    """Median wall time [s] of ``fn()`` over ``repeat`` runs (after one warm-up)."""
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def payload_errors(nominal, plant, qs, vs) -> str:
    body = payload_body(nominal)
    est = estimate_parameters(
        nominal, stacked_regressor(nominal, qs, vs), parameter_vector(nominal), bodies=body
    )
    got = payload_from_estimate(nominal, est)
    cols = body_columns(nominal, body)
    added = parameter_vector(plant)[cols] - parameter_vector(nominal)[cols]
    truth = nominal.model.frames[nominal.ee_frame_id].placement.actInv(
        pin.Inertia.FromDynamicParameters(added)
    )
    if got.centroid_ee_m is None:
        return f"mass {got.mass_kg:.6g} kg (true {truth.mass:g}): no centroid ({est.method})"
    inertia = np.linalg.norm(got.inertia_kg_m2 - truth.inertia) / np.linalg.norm(truth.inertia)
    return (
        f"mass {abs(got.mass_kg - truth.mass) / truth.mass:.2e} relative (std {got.mass_std_kg:.2e} kg), "
        f"centroid {np.linalg.norm(got.centroid_ee_m - truth.lever):.2e} m, "
        f"inertia about the centroid {inertia:.2e} relative (Frobenius), {est.method}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=15.0, help="data length [s] (default 15)")
    parser.add_argument("--rate-hz", type=float, default=100.0, help="sample rate [Hz] (default 100)")
    parser.add_argument("--payload-kg", type=float, default=20.0, help="payload mass [kg] (default 20)")
    parser.add_argument("--noise", type=float, default=1e-4, help="noise on q and v (default 1e-4)")
    parser.add_argument("--repeat", type=int, default=7, help="timed repeats (default 7)")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(2026)
    nominal = load_robot("ssrms", base="paper-light")
    plant = perturb_robot(nominal, PlantUncertainty(payload_kg=args.payload_kg), rng)
    n = int(round(args.seconds * args.rate_hz))
    qs, vs = samples(plant, n, rng)
    known = parameter_vector(nominal)
    body = payload_body(nominal)

    def payload():
        estimate_parameters(nominal, stacked_regressor(nominal, qs, vs), known, bodies=body)

    def all_bodies():
        y = stacked_regressor(nominal, qs, vs)
        identifiable_parameters(nominal, y)
        estimate_parameters(nominal, y, known, bodies=[0, body])

    small = perturb_robot(nominal, PlantUncertainty(payload_kg=1.0, payload_size_m=0.05), rng)
    qs_small, vs_small = samples(small, n, rng)
    vs_small = vs_small + 0.05 * rng.normal(size=vs_small.shape)
    methods = []

    def constrained():
        y = stacked_regressor(nominal, qs_small, vs_small)
        methods.append(estimate_parameters(nominal, y, known, bodies=body).method)

    print(
        f"payload identification, SSRMS (100 kg base), {n} samples ({args.seconds:g} s at {args.rate_hz:g} Hz)"
    )
    print(f"median of {args.repeat} runs, one core:")
    t_reg = timed(lambda: stacked_regressor(nominal, qs, vs), args.repeat)
    print(f"  regressor alone            {t_reg:.3f} s")
    print(f"  payload (regressor + fit)  {timed(payload, args.repeat):.3f} s")
    print(f"  all bodies (+ rank, 20 unknowns) {timed(all_bodies, args.repeat):.3f} s")
    t_con = timed(constrained, args.repeat)
    print(f"  constrained (1 kg payload, noisy) {t_con:.3f} s ({methods[-1]})")
    print("payload errors:")
    print(f"  noise-free: {payload_errors(nominal, plant, qs, vs)}")
    qn = qs + args.noise * rng.normal(size=qs.shape)
    qn[:, 3:7] /= np.linalg.norm(qn[:, 3:7], axis=1)[:, None]
    vn = vs + args.noise * rng.normal(size=vs.shape)
    print(f"  noise {args.noise:g} on q and v: {payload_errors(nominal, plant, qn, vn)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
