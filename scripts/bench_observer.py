"""Speed of the momentum observer (issue 25): ``python scripts/bench_observer.py``

Times :func:`fsjf.diagnosis.momentum_residual` on ``--seconds`` (default 40) of telemetry at
``--rate-hz`` (default 100) of SSRMS, ``--repeat`` times (default 7), in this one process (one
core), and prints the median, min and max wall time [s] and the median's multiple of real
time.  The telemetry is a smooth motion of every joint and of the base (sums of sines, the
Table 2 base) with sinusoidal commands: the observer's cost is per sample (one ``rnea``, one
Coriolis matrix), whatever the motion, so the motion need not be a simulated one.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

import fsjf
from fsjf.diagnosis import momentum_residual


def telemetry(robot, seconds: float, rate_hz: float):
    """``(t (N,), q (N, nq), v (N, nv), tau_cmd (N, nv))`` of a smooth motion."""
    t = np.arange(int(seconds * rate_hz) + 1) / rate_hz
    n = robot.n_joints
    phase = np.arange(n)
    angles = 0.5 * np.sin(0.3 * t[:, None] + phase)
    rates = 0.15 * np.cos(0.3 * t[:, None] + phase)
    q = np.zeros((t.size, robot.nq))
    q[:, 6] = 1.0
    v = np.zeros((t.size, robot.nv))
    for i, ti in enumerate(t):
        twist = np.concatenate([0.01 * np.sin([ti, 2 * ti, 3 * ti]), 0.002 * np.cos([ti, 2 * ti, 3 * ti])])
        q[i, :7] = pin.SE3ToXYZQUAT(pin.exp6(twist * 0.1))
    q[:, 7:] = angles
    v[:, :6] = 0.001 * np.sin(t[:, None] + np.arange(6))
    v[:, 6:] = rates
    tau = np.zeros_like(v)
    tau[:, 6:] = 10.0 * np.sin(0.7 * t[:, None] + phase)
    return t, q, v, tau


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=40.0, help="telemetry length [s] (default 40)")
    parser.add_argument("--rate-hz", type=float, default=100.0, help="telemetry rate [Hz] (default 100)")
    parser.add_argument("--repeat", type=int, default=7, help="timed repeats (default 7)")
    args = parser.parse_args()
    robot = fsjf.load_robot("ssrms")
    t, q, v, tau = telemetry(robot, args.seconds, args.rate_hz)
    momentum_residual(robot, t[:10], q[:10], v[:10], tau[:10], 5.0)  # warm up
    times = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        momentum_residual(robot, t, q, v, tau, 5.0)
        times.append(time.perf_counter() - start)
    median = statistics.median(times)
    print(
        f"momentum observer, SSRMS, {t.size} samples ({args.seconds:g} s at {args.rate_hz:g} Hz), {args.repeat} runs:"
    )
    print(
        f"  median {median:.3f} s (min {min(times):.3f}, max {max(times):.3f}): {args.seconds / median:.0f}x real time"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
