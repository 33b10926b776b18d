"""How much sensor noise the momentum observer stands (issue 25): ``python scripts/fdi_noise.py``

On fail-during-track's task (SSRMS, the Table 2 base, a digital controller at 100 Hz that
keeps commanding every joint it believes active):

1. the run whose joint 3 fails free at 12 s, and the fault-free run, both to 17 s;
2. for each rate-noise level (``--rate-noise``, rad/s on the joint rates and the base angular
   rates; angle noise a tenth of it, in rad), the levels from ``calibration`` fault-free noise
   draws (fsjf's rule: ``--factor`` (3) x max |r| + 0.1 N m, persistence 0.05 s; gain ``--gain``;
   the smoothed channel's pole ``--smoothing`` (5 /s; 0: the raw residual only));
3. **the smallest torque loss detected within 1 s**, per joint: a loss of ``d`` N m from 12 s
   on is, to the observer, a commanded torque ``d`` above the applied one (the residual is
   linear in the command), so it is added to the fault-free telemetry's command and ``d``
   is bisected; a fresh fault-free draw (not calibrated on) must raise no alarm;
4. **the real failure** at each noise level (seeded): when joint 3 is detected, whether it
   is isolated, on which channel (raw or smoothed), and whether any other joint is flagged
   (isolated instead, or coupled).

Prints a Markdown table.  Base linear velocity and position are not noised (no sensor is modelled).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.diagnosis import (
    calibrate_thresholds,
    diagnose,
    momentum_residual,
    persistent_crossings,
    sample_telemetry,
)
from fsjf.diagnosis.telemetry import Telemetry
from fsjf.scenarios import load_scenario
from fsjf.scenarios.events import event_task
from fsjf.scenarios.events.event_spec import initial_modes, mode_events
from fsjf.scenarios.runner import initial_configuration, scenario_robot
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import ModeSchedule

T_FAIL, T_END, RATE = 12.0, 17.0, 100.0


def runs():
    """``(robot, failed run, fault-free run)`` to ``T_END``."""
    sc = load_scenario("fail-during-track")
    robot = scenario_robot(sc, None, None, None)
    q0 = initial_configuration(robot, sc)
    controller = event_task._nominal(robot, Partition.for_robot(robot, sc.passive), sc, q0, "auto")[0]
    schedule = ModeSchedule.for_robot(
        robot, initial_modes(sc.passive, sc.locked), mode_events(sc.events), t_span=(0.0, T_END)
    )
    armed = event_task._armed_modes(schedule)
    believed = [k for k, m in armed.items() if m == "active"]
    grid = np.arange(int(T_END * RATE) + 1) / RATE
    common = {
        "t_eval": grid,
        "rtol": 1e-10,
        "atol": 1e-10,
        "control_period_s": 1.0 / RATE,
        "believed_active": believed,
    }

    def law(t, q, v, modes):
        return controller.closed_loop(t, q, v, armed)

    failed = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule, law, **common)
    quiet = ModeSchedule.for_robot(robot, armed, [], t_span=(0.0, T_END))
    fault_free = simulate_with_events(robot, q0, np.zeros(robot.nv), (0.0, T_END), quiet, law, **common)
    return robot, failed, fault_free


def noisy(run, rate_noise_rad_s: float, seed: int) -> Telemetry:
    return sample_telemetry(
        run.t, run.q, run.v, run.tau_cmd, rate_hz=RATE, seed=seed,
        rate_noise_deg_s=math.degrees(rate_noise_rad_s), angle_noise_deg=math.degrees(rate_noise_rad_s / 10.0),
    )  # fmt: skip


def detected_within(robot, tel: Telemetry, thresholds, row: int, loss: float, gain: float) -> float | None:
    """Detection time [s] after ``T_FAIL`` of a ``loss`` [N m] on ``row``, or None (> 1 s)."""
    cmd = tel.tau_cmd.copy()
    cmd[tel.t >= T_FAIL - 1e-9, row] += loss
    res = momentum_residual(robot, tel.t, tel.q, tel.v, cmd, gain)
    hits = [
        c.detected_s for c in persistent_crossings(res, thresholds) if c.row == row and c.detected_s >= T_FAIL
    ]
    return None if not hits or min(hits) - T_FAIL > 1.0 else min(hits) - T_FAIL


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--rate-noise", default="1e-6,1e-5,1e-4", help="rate noise std [rad/s], comma separated"
    )
    parser.add_argument("--calibration", type=int, default=3, help="fault-free noise draws for the levels")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--gain", type=float, default=5.0, help="observer gain K_O [1/s] (default 5)")
    parser.add_argument(
        "--factor", type=float, default=3.0, help="level = factor x max |r| + 0.1 N m (default 3)"
    )
    parser.add_argument(
        "--smoothing", type=float, default=5.0, help="smoothed channel's pole K_S [1/s] (default 5; 0: none)"
    )
    args = parser.parse_args()
    if not args.smoothing >= 0.0:
        parser.error(f"--smoothing: a pole >= 0 1/s (0: none), got {args.smoothing}")
    smoothing = args.smoothing if args.smoothing > 0.0 else None
    robot, failed, fault_free = runs()
    print(
        f"fail-during-track to {T_END:g} s at {RATE:g} Hz, K_O = {args.gain:g} /s, K_S = {smoothing} /s, "
        f"factor {args.factor:g}; joint 3 free at {T_FAIL:g} s"
    )
    print()
    print(
        "| rate noise [rad/s] | smallest loss seen within 1 s [N m], joints 1..7 | false alarms "
        "| real failure of joint 3: kind, delay [s] | other joints flagged |"
    )
    print("|---:|---|---:|---|---|")
    for sigma in (float(x) for x in args.rate_noise.split(",")):
        calib = [momentum_residual(robot, *_arrays(noisy(fault_free, sigma, args.seed + 10 + i)), args.gain)
                 for i in range(args.calibration)]  # fmt: skip
        thresholds = calibrate_thresholds(
            calib, factor=args.factor, floor=0.1, persistence_s=0.05, smoothing_per_s=smoothing
        )
        fresh = noisy(fault_free, sigma, args.seed + 99)
        alarms = [
            c.row
            for c in persistent_crossings(momentum_residual(robot, *_arrays(fresh), args.gain), thresholds)
        ]
        smallest = []
        for k in robot.joint_numbers:
            row = robot.v_index(k)
            lo, hi = 0.0, 1e4
            if detected_within(robot, fresh, thresholds, row, hi, args.gain) is None:
                smallest.append("-")
                continue
            for _ in range(30):
                mid = math.sqrt(max(lo, 1e-3) * hi)
                lo, hi = (
                    (lo, mid)
                    if detected_within(robot, fresh, thresholds, row, mid, args.gain) is not None
                    else (mid, hi)
                )
                if hi / max(lo, 1e-3) < 1.05:
                    break
            smallest.append(f"{hi:.3g}")
        report = diagnose(robot, noisy(failed, sigma, args.seed), thresholds, gain=args.gain)
        found = [
            f"joint {f.joint}: {f.kind}, {f.detected_s - T_FAIL:.2f} ({f.channel})" for f in report.faults
        ]
        flagged = [c.joint for c in report.coupled] + [u.joint for u in report.faults if u.joint != 3]
        print(
            f"| {sigma:g} | {', '.join(smallest)} | {len(alarms)} | {'; '.join(found) or 'none detected'} "
            f"| {', '.join(map(str, flagged)) or 'none'} |"
        )
    return 0


def _arrays(tel: Telemetry):
    return tel.t, tel.q, tel.v, tel.tau_cmd


if __name__ == "__main__":
    raise SystemExit(main())
