"""Benchmark of the global-index machinery (issue 4).  ``python scripts/bench.py [--quick]``

In one run it prints, with medians over repeats (machines are shared and noisy):

1. accuracy: the batched path against the single-state path (fsjf.coupling.indices.local_indices)
   on 1000 random states, both forms, every index (fsjf.coupling.batch_check.compare_with_single_path,
   the tolerance of tests/test_batch.py);
2. microseconds per state of the straightforward loop (local_indices, both forms, per
   state: the reference implementation), of the batched path on one core, and their ratio;
3. the wall time of a global evaluation on 1 and on 2 worker processes, and the speed-up;
4. the wall time of ``fsjf global --samples 100000 --jobs 2`` (a fresh process);
5. Sobol' against random: the standard error of the mean over 16 independent streams
   (scrambles), at several sample counts;
6. with ``--ocp``: the optimal-control planner instead (``scripts/bench_ocp.py``: solve time
   per 40 s scenario, iterations, RK4 vs Euler knots, open loop vs feedback final errors).

BLAS is pinned to one thread (before numpy is imported), so "one core" means one core.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from fsjf.analysis.sampling import RobotSpec, SamplingDomain, cached_robot, global_indices, unit_samples  # noqa: E402
from fsjf.coupling.batch import batch_indices  # noqa: E402
from fsjf.coupling.batch_check import compare_with_single_path  # noqa: E402
from fsjf.coupling.indices import index_terms, local_indices  # noqa: E402
from fsjf.coupling.partition import Partition  # noqa: E402
from fsjf.motion.child_call import cpu_seconds  # noqa: E402

LIGHT = RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


def _states(robot, n: int, seed: int) -> np.ndarray:
    domain = SamplingDomain.create(robot.n_joints)
    return domain.configurations(
        unit_samples("random", domain.dimension(robot.joint_numbers), seed, 0, n), robot.joint_numbers
    )


def accuracy(robot, partition, n: int = 1000):
    """:class:`fsjf.coupling.batch.SinglePathComparison` of both forms over n random states."""
    return compare_with_single_path(robot, partition, _states(robot, n, 123))


def per_state_us(fn, n: int, repeats: int) -> tuple[float, float]:
    """(median, best) microseconds per state over ``repeats`` runs."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(times), min(times)


def wall(fn, repeats: int) -> float:
    return wall_and_cpu(fn, repeats)[0]


def wall_and_cpu(fn, repeats: int) -> tuple[float, float]:
    """Median wall time and median CPU time (incl. worker processes) of ``fn`` [s]."""
    walls, cpus = [], []
    for _ in range(repeats):
        c0, t0 = cpu_seconds(), time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(cpu_seconds() - c0)
    return statistics.median(walls), statistics.median(cpus)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and states")
    parser.add_argument("--skip-cli", action="store_true", help="do not time the fsjf command")
    parser.add_argument("--ocp", action="store_true", help="benchmark the OCP planner (scripts/bench_ocp.py)")
    args = parser.parse_args(argv)
    if args.ocp:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import bench_ocp

        return bench_ocp.main(["--repeats", "1" if args.quick else "3"])
    repeats = 3 if args.quick else 7

    robot = cached_robot(LIGHT)
    partition = Partition.for_robot(robot, [1])
    print("fsjf benchmark: SSRMS, m_0 = 100 kg, I_0 = diag(100) kg m^2 (Section 5.2.1), joint 1 passive")
    print(
        f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; medians of {repeats} runs\n"
    )

    print("1. batched == single-state path, 1000 random states, both forms, every index")
    print("   tolerance |b - s| <= 1e-10 |s| + 1e-12 sigma_max^k (the 2nd term: rounding-noise values)")
    for label, rob, passive in (
        ("passive [1]", robot, [1]),
        ("passive [1, 4]", robot, [1, 4]),
        ("passive [1], 4,7 locked", cached_robot(LIGHT.with_locked({4: -1.0, 7: 0.0})), [1]),
    ):
        check = accuracy(rob, Partition.for_robot(rob, passive), 300 if args.quick else 1000)
        verdict = "ok" if check.agrees else "FAIL"
        print(
            f"   {label:<24} max normalized error {check.max_normalized_error:.2e} ({verdict}); genuine "
            f"values: {check.genuine}, max relative error {check.max_relative_error:.1e}; noise values: "
            f"{check.noise}"
        )

    print("\n2. microseconds per state, full index set in both forms, one core")
    n_ref = 100 if args.quick else 200
    qs_ref = _states(robot, n_ref, 1)

    def reference_loop():
        for q in qs_ref:
            local_indices(robot, partition, q, "exact")
            local_indices(robot, partition, q, "paper")

    def shared_terms_loop():  # what `fsjf indices --form both` does: one StateTerms for both forms
        for q in qs_ref:
            terms = index_terms(robot, partition, q)
            local_indices(robot, partition, q, "exact", terms=terms)
            local_indices(robot, partition, q, "paper", terms=terms)

    n_batch = 8192
    qs = _states(robot, n_batch, 2)
    batch_indices(robot, partition, qs[:64])  # warm up
    batch_us, batch_best = per_state_us(lambda: batch_indices(robot, partition, qs), n_batch, repeats)
    ref_us, ref_best = per_state_us(reference_loop, n_ref, repeats)
    shared_us, shared_best = per_state_us(shared_terms_loop, n_ref, repeats)
    print(f"   straightforward loop (local_indices x 2 forms): {ref_us:9.1f} us/state (best {ref_best:.1f})")
    print(
        f"   the same, one StateTerms for both forms:       {shared_us:9.1f} us/state (best {shared_best:.1f})"
    )
    print(
        f"   batched path (fsjf.coupling.batch.batch_indices):        {batch_us:9.2f} us/state (best {batch_best:.2f})"
    )
    print(f"   speed-up (medians): {ref_us / batch_us:.0f}x")

    print("\n3. global evaluation (sampling + evaluation + statistics), 1 vs 2 worker processes")
    n_global = 65536
    global_indices(LIGHT, [1], samples=4096, jobs=1)  # imports, caches
    t1, c1 = wall_and_cpu(lambda: global_indices(LIGHT, [1], samples=n_global, jobs=1), max(3, repeats // 2))
    t2, c2 = wall_and_cpu(lambda: global_indices(LIGHT, [1], samples=n_global, jobs=2), max(3, repeats // 2))
    print(
        f"   {n_global} states: 1 worker {t1:.2f} s ({t1 / n_global * 1e6:.1f} us/state), "
        f"2 workers {t2:.2f} s ({t2 / n_global * 1e6:.1f} us/state); scaling 1 -> 2: {t1 / t2:.2f}x"
    )
    print(
        f"   CPU time: 1 worker {c1:.2f} s, 2 workers {c2:.2f} s in all (parallel efficiency "
        f"{c1 / c2:.0%}; the wall-time scaling on two free cores would be ~{2 * c1 / c2:.1f}x)"
    )

    print(f"   (load average now {os.getloadavg()[0]:.2f}: other processes share the 2 cores)")

    if not args.skip_cli:
        print("\n4. `fsjf global --samples 100000 --jobs 2` (fresh process, wall time incl. start-up)")
        exe = Path(sys.executable).with_name("fsjf")
        cmd = [str(exe), "global", "--samples", "100000", "--jobs", "2", "--quiet", "--json"]
        t_cli = wall(lambda: subprocess.run(cmd, check=True, capture_output=True), 3)
        print(f"   {t_cli:.2f} s (median of 3)")

    print("\n5. Sobol' vs random: standard error of the mean over 16 independent streams")
    names = ("w_pA", "eta_ptau", "w_eA", "eta_etau")
    print(f"   {'n':>6} " + " ".join(f"{n + ' rnd/sob':>24}" for n in names))
    for n in (256, 1024) if args.quick else (256, 1024, 4096):
        errors = {}
        for sampler in ("random", "sobol"):
            rep = global_indices(LIGHT, [1], samples=16 * n, replicates=16, sampler=sampler, seed=7, jobs=2)
            errors[sampler] = [rep.indices["exact"][k].stderr * 4.0 for k in names]  # one stream's error
        cells = [
            f"{r:.1e}/{s:.1e} ({r / s:4.1f}x)" for r, s in zip(errors["random"], errors["sobol"], strict=True)
        ]
        print(f"   {n:>6} " + " ".join(f"{c:>24}" for c in cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
