"""The fault-detection study (``fsjf fdi``): random failures during a task, and fault-free runs.

On a scenario's nominal motion (its controller run as a digital one at ``rate_hz``, which keeps
commanding every joint it believes active, as in :mod:`fsjf.scenarios.events.event_detect`):

- **faulty trials**: a random joint among those active at the start fails at a random time in
  ``[earliest_s, latest_s]`` (on the telemetry grid) and a random kind (``free`` or
  ``locked``); the run goes on for ``watch_s`` with the controller unaware.  Its telemetry
  (the fault-free motion before the failure, the failed one after) goes to the observer;
- **fault-free trials**: the nominal motion to ``latest_s + watch_s``, each with its own
  noise draw: every fault found there is a false alarm.

Each trial draws its noise, its observer model (``mass_uncertainty``) and, if faulty, its
failure from ``np.random.SeedSequence(seed, spawn_key=(kind, trial))``, so the results are
bit-identical for any number of workers.  The levels of each trial come from three fault-free
noise draws through that trial's observer (:func:`fsjf.diagnosis.thresholds.calibrate_thresholds`).
A trial does not re-plan: whether the recovered task succeeds is measured by the recovery
trials of :mod:`fsjf.scenarios.studies.fdi_recovery` (``fsjf fdi --recover N``), the same
failures run to the task's end, at two re-plans each (about 100-200 s).

A faulty trial's record gives the failure drawn, the decision (the isolated joint, its kind,
the delay, the isolation ratio, the coupled rows), the joint's level, and two measures of the
true loss [N m]: ``loss_nm``, ``|tau_applied - tau_cmd|`` on the failed joint at the first
sample after the failure, and ``shown_loss_nm``, the largest ``|r|`` that loss gives through
the observer's filter over the watch (the applied torques: a lock's impulse is not in it), with
``shown_smoothed_loss_nm`` the same through the smoothing pole too; ``level_nm`` and
``smoothed_level_nm`` are the joint's levels on the two channels, ``detected_channel`` the one
that detected.
A joint the decision lists as not detectable carries its reason.
"""

from __future__ import annotations

import functools
import time
from dataclasses import asdict, dataclass

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.diagnosis.observer import filtered, smooth_samples
from fsjf.diagnosis.report import diagnose
from fsjf.diagnosis.telemetry import sample_telemetry
from fsjf.errors import InvalidArgumentError
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot
from fsjf.scenarios.events import event_task
from fsjf.scenarios.events.event_spec import initial_modes
from fsjf.scenarios.runner import initial_configuration, scenario_robot
from fsjf.scenarios.spec import load_scenario
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import ModeEvent, ModeSchedule

#: Wall-time budget of a faulty trial's run [s]: a failure that makes the unaware controller's
#: run stiff (measured: one trial of 100 ran for minutes) stops there, ``completed: false``, and
#: is judged on the samples it has.
TRIAL_WALL_S = 20.0
#: The kinds of failure drawn, and what the observer should call them.
FAILURE_KINDS = {"free": "free-swinging", "locked": "locked"}


@dataclass(frozen=True)
class FdiStudy:
    """A study's settings (module docstring).  Noise std in deg and deg/s, ``mass_uncertainty``
    a relative bound in [0, 1), times [s], the observer gain [1/s] and level rule as
    :mod:`fsjf.scenarios.events.detect_spec`'s."""

    scenario: str = "fail-during-track"
    trials: int = 100
    seed: int = 0
    noise_deg: float = 0.0
    noise_deg_s: float = 0.0
    mass_uncertainty: float = 0.0
    rate_hz: float = 100.0
    gain_per_s: float = 5.0
    smoothing_per_s: float = 5.0
    factor: float = 3.0
    floor_nm: float = 0.1
    persistence_s: float = 0.05
    watch_s: float = 2.0
    earliest_s: float = 2.0
    latest_s: float = 10.0

    def __post_init__(self) -> None:
        if not 0.0 < self.earliest_s < self.latest_s:
            raise InvalidArgumentError(
                "latest_s", self.latest_s, f"a time after earliest_s = {self.earliest_s} s"
            )
        if not 0.0 <= self.mass_uncertainty < 1.0:
            raise InvalidArgumentError(
                "mass_uncertainty", self.mass_uncertainty, "a relative bound in [0, 1)"
            )
        if not self.smoothing_per_s >= 0.0:
            raise InvalidArgumentError(
                "smoothing_per_s", self.smoothing_per_s, "a pole >= 0 1/s (0: the raw residual only)"
            )
        if self.noise_deg < 0.0 or self.noise_deg_s < 0.0:
            raise InvalidArgumentError(
                "noise", (self.noise_deg, self.noise_deg_s), "standard deviations >= 0"
            )

    @property
    def span_s(self) -> float:
        """The fault-free run's length [s]."""
        return self.latest_s + self.watch_s

    def as_dict(self) -> dict:
        return asdict(self)


@functools.lru_cache(maxsize=4)
def nominal(study: FdiStudy):
    """``(robot, controller law, believed joints, armed modes, fault-free run, grid)``, once per
    process: the scenario's nominal controller run as a digital one over ``span_s``."""
    scenario = load_scenario(study.scenario)
    if study.span_s > scenario.duration_s:
        raise InvalidArgumentError(
            "latest_s",
            study.latest_s,
            f"at most {scenario.duration_s - study.watch_s:g} s (the task's length minus the watch)",
        )
    robot = scenario_robot(scenario, None, None, None)
    q0 = initial_configuration(robot, scenario)
    controller = event_task._nominal(
        robot, Partition.for_robot(robot, scenario.passive), scenario, q0, "auto"
    )[0]
    start = ModeSchedule.for_robot(
        robot, initial_modes(scenario.passive, scenario.locked), [], t_span=(0.0, 1.0)
    )
    armed = event_task._armed_modes(start)
    believed = tuple(k for k, m in armed.items() if m == "active")

    def law(t, q, v, modes):
        return controller.closed_loop(t, q, v, armed)

    grid = np.arange(int(np.floor(study.span_s * study.rate_hz + 1e-9)) + 1) / study.rate_hz
    quiet = ModeSchedule.for_robot(robot, armed, [], t_span=(0.0, study.span_s))
    fault_free = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, study.span_s), quiet, law, believed_active=believed,
        control_period_s=1.0 / study.rate_hz, t_eval=grid, rtol=1e-10, atol=1e-10,
    )  # fmt: skip
    if fault_free.status != 0:
        raise InvalidArgumentError(
            "scenario", study.scenario, f"a nominal run that completes ({fault_free.message})"
        )
    return robot, law, believed, armed, fault_free, grid


def _telemetry(study: FdiStudy, t, q, v, cmd, seed: int):
    return sample_telemetry(
        t, q, v, cmd, rate_hz=study.rate_hz, angle_noise_deg=study.noise_deg,
        rate_noise_deg_s=study.noise_deg_s, seed=seed,
    )  # fmt: skip


def draw_trial(study: FdiStudy, kind: str, index: int, robot, believed) -> tuple:
    """``(noise_seed, observer robot, fault)`` of trial ``index`` of ``kind``, from its own
    ``SeedSequence`` (module docstring); ``fault`` is ``(joint, mode, t_f [s])`` for a faulty
    trial (``t_f`` on the telemetry grid), ``None`` for a fault-free one."""
    seeds = np.random.SeedSequence(study.seed, spawn_key=(0 if kind == "faulty" else 1, index))
    rng = np.random.default_rng(seeds)
    noise_seed = int(rng.integers(2**31))
    observer = robot
    if study.mass_uncertainty > 0.0:
        observer = perturb_robot(robot, PlantUncertainty.relative(study.mass_uncertainty), rng)
    if kind != "faulty":
        return noise_seed, observer, None
    joint = int(rng.choice(believed))
    mode = str(rng.choice(sorted(FAILURE_KINDS)))
    t_f = float(
        np.round((study.earliest_s + rng.random() * (study.latest_s - study.earliest_s)) * study.rate_hz)
        / study.rate_hz
    )
    return noise_seed, observer, (joint, mode, t_f)


def run_trial(task: tuple) -> dict:
    """One trial ``(study, kind, index)``, ``kind`` ``"faulty"`` or ``"fault-free"``: its record."""
    study, kind, index = task
    start = time.perf_counter()
    robot, law, believed, armed, fault_free, grid = nominal(study)
    noise_seed, observer, fault = draw_trial(study, kind, index, robot, believed)
    ff = (fault_free.t, fault_free.q, fault_free.v, fault_free.tau_cmd)
    calibration = [_telemetry(study, *ff, noise_seed + 1 + i) for i in range(3)]
    rule = {
        "gain": study.gain_per_s,
        "factor": study.factor,
        "floor": study.floor_nm,
        "persistence_s": study.persistence_s,
        "model_error": study.mass_uncertainty,
        "smoothing_per_s": study.smoothing_per_s,
    }
    if kind == "fault-free":
        report = diagnose(observer, _telemetry(study, *ff, noise_seed), calibration, **rule)
        return {
            "kind": kind, "trial": index, "alarms": [f.as_dict() for f in report.faults],
            "hours": float(fault_free.t[-1] - fault_free.t[0]) / 3600.0, "wall_s": time.perf_counter() - start,
        }  # fmt: skip
    joint, mode, t_f = fault
    i_f = int(np.flatnonzero(np.abs(grid - t_f) <= 1e-9)[0])
    i_end = min(i_f + int(round(study.watch_s * study.rate_hz)), grid.size - 1)
    end = float(grid[i_end])  # on the grid: t_f + watch_s may fall a bit short of it
    schedule = ModeSchedule.for_robot(robot, armed, [ModeEvent(joint, mode, t_s=t_f)], t_span=(t_f, end))
    after = simulate_with_events(
        robot, fault_free.q[i_f], fault_free.v[i_f], (t_f, end), schedule, law, believed_active=believed,
        control_period_s=1.0 / study.rate_hz, t_eval=grid[i_f : i_end + 1],
        rtol=1e-10, atol=1e-10, max_wall_s=TRIAL_WALL_S,
    )  # fmt: skip
    row = robot.v_index(joint)
    lost = after.tau[:, row] - after.tau_cmd[:, row]
    loss = float(np.abs(lost[1])) if after.t.size > 1 else 0.0
    through_raw = filtered(after.t, lost, study.gain_per_s)
    shown = float(np.abs(through_raw).max())
    smoothing = study.smoothing_per_s or None
    shown_smoothed = (
        None if smoothing is None else float(np.abs(smooth_samples(after.t, through_raw, smoothing)).max())
    )
    record = [
        np.concatenate([a[:i_f], b])
        for a, b in zip(ff, (after.t, after.q, after.v, after.tau_cmd), strict=True)
    ]
    report = diagnose(observer, _telemetry(study, *record, noise_seed), calibration, **rule)
    first = min(report.faults, key=lambda f: f.detected_s, default=None)
    quiet = {u.joint: u for u in report.not_detectable}
    return {
        "kind": kind, "trial": index, "joint": joint, "mode": mode, "t_fail_s": t_f, "loss_nm": loss,
        "shown_loss_nm": shown, "shown_smoothed_loss_nm": shown_smoothed, "completed": after.status == 0,
        "detected": first is not None, "detected_channel": None if first is None else first.channel,
        "isolated": first is not None and first.joint == joint and len({f.joint for f in report.faults}) == 1,
        "typed": first is not None and first.kind == FAILURE_KINDS[mode],
        "detected_joint": None if first is None else first.joint, "detected_kind": None if first is None else first.kind,
        "isolation_ratio": None if first is None else first.isolation_ratio,
        "coupled": [c.joint for c in report.coupled],
        "delay_s": None if first is None else first.detected_s - t_f,
        "level_nm": float(report.thresholds.levels[row]),
        "smoothed_level_nm": None if report.thresholds.smoothed_levels is None
        else float(report.thresholds.smoothed_levels[row]),
        "not_detectable": joint in quiet, "not_detectable_reason": quiet[joint].reason if joint in quiet else None,
        "wall_s": time.perf_counter() - start,
    }  # fmt: skip


__all__ = ["FAILURE_KINDS", "TRIAL_WALL_S", "FdiStudy", "draw_trial", "nominal", "run_trial"]
