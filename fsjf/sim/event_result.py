"""The result of a run with joint-mode events: samples, the record of every event, modes over time.

:class:`EventResult` is a :class:`~fsjf.sim.results.SimulationResult` (so
:func:`~fsjf.sim.results.save_result` and :func:`~fsjf.sim.monitors.monitor` take it), in the
full model's layout throughout; its ``metadata`` adds ``initial_modes``, ``mode_events``
(one JSON-ready dict per :class:`ModeChange`) and ``mode_segments``.  In the metadata's
``passive`` / ``active`` lists a joint counts as passive when it is not active at the start
(free or locked); the modes over time are in ``mode_segments``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from fsjf.robot.free_flyer import normalize_configuration
from fsjf.sim.results import SimulationResult


@dataclass(frozen=True, eq=False)
class ModeChange:
    """One event as it happened.

    Attributes:
        t_s: when [s].
        joint: the joint number (1-based); ``old_mode`` -> ``new_mode``.
        cause: ``"time"`` or ``"condition"``; ``label``: the event's label;
            ``event_index``: its index in the schedule's events.
        q: (nq,) the configuration at the event (unchanged by it).
        v_before, v_after: (nv,) velocity just before and just after (LOCAL base twist).
        kinetic_energy_before_J, kinetic_energy_after_J: 0.5 v^T M(q) v [J].
        impulse_Nms: ``{joint number: brake impulse [N m s]}`` on the braked rows (a lock;
            empty otherwise): ``M (v_after - v_before) = sum_k e_k impulse_k``.
    """

    t_s: float
    joint: int
    old_mode: str
    new_mode: str
    cause: str
    label: str
    event_index: int
    q: np.ndarray
    v_before: np.ndarray
    v_after: np.ndarray
    kinetic_energy_before_J: float
    kinetic_energy_after_J: float
    impulse_Nms: dict = field(default_factory=dict)

    @property
    def velocity_jump(self) -> np.ndarray:
        """(nv,) ``v_after - v_before``."""
        return self.v_after - self.v_before

    def as_dict(self) -> dict:
        """JSON-ready (lists for arrays, joint numbers as string keys)."""
        return {
            "t_s": float(self.t_s),
            "joint": int(self.joint),
            "old_mode": self.old_mode,
            "new_mode": self.new_mode,
            "cause": self.cause,
            "label": self.label,
            "event_index": int(self.event_index),
            "velocity_jump": self.velocity_jump.tolist(),
            "kinetic_energy_before_J": float(self.kinetic_energy_before_J),
            "kinetic_energy_after_J": float(self.kinetic_energy_after_J),
            "impulse_Nms": {str(k): float(x) for k, x in self.impulse_Nms.items()},
        }


@dataclass(eq=False)
class EventResult(SimulationResult):
    """A :class:`~fsjf.sim.results.SimulationResult` with joint-mode events.

    Attributes:
        (those of SimulationResult: t (N,) [s], q (N, nq), v (N, nv), tau (N, nv) [N m], ...)
        events: the :class:`ModeChange` records, in the order they happened.
        modes: (N, n) str, the mode of each model joint (columns: ``joint_numbers``) at
            each sample (a sample at an event time has the mode of the samples it sits with:
            before the event for the last sample of a segment, after for the first).
        joint_numbers: the columns of ``modes``.
        mode_segments: ``((t_start, t_end, {joint: mode}), ...)`` [s].
    """

    events: tuple[ModeChange, ...] = ()
    modes: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype="<U6"))
    joint_numbers: tuple[int, ...] = ()
    mode_segments: tuple = ()

    def mode_of(self, joint: int) -> np.ndarray:
        """(N,) the mode of ``joint`` at each sample."""
        return self.modes[:, self.joint_numbers.index(int(joint))]

    @classmethod
    def build(cls, setup, robot, schedule, samples, segments, records, status, message, nfev, dense):
        """Assemble the run of :func:`fsjf.sim.events.simulate_with_events`."""
        nq, nv, numbers = robot.nq, robot.nv, robot.joint_numbers
        t = np.concatenate([s[0] for s in samples]) if samples else np.zeros(0)
        q = np.concatenate([s[1] for s in samples]) if samples else np.zeros((0, nq))
        v = np.concatenate([s[2] for s in samples]) if samples else np.zeros((0, nv))
        tau = np.concatenate([s[3] for s in samples]) if samples else np.zeros((0, nv))
        tau_cmd = np.concatenate([s[5] for s in samples]) if samples else np.zeros((0, nv))
        modes = [
            np.array([[s[4][k] for k in numbers]] * len(s[0]), dtype="<U6").reshape(-1, len(numbers))
            for s in samples
        ]
        meta = setup.metadata("torque-events")
        meta["nfev"] = int(nfev)
        meta["initial_modes"] = {str(k): m for k, m in schedule.initial_modes.items()}
        meta["mode_events"] = [r.as_dict() for r in records]
        seg = _merged_segments(segments)
        meta["mode_segments"] = [[a, b, {str(k): x for k, x in m.items()}] for a, b, m in seg]
        return cls(
            t=t, q=q, v=v, tau=tau, status=int(status), message=message, metadata=meta,
            wall_s=time.perf_counter() - setup.start, dense=dense, events=tuple(records),
            modes=np.concatenate(modes) if modes else np.zeros((0, len(numbers)), dtype="<U6"),
            joint_numbers=tuple(numbers), mode_segments=seg, tau_cmd=tau_cmd,
        )  # fmt: skip


def _merged_segments(segments) -> tuple:
    """``((t_start, t_end, modes), ...)`` with neighbours of the same modes joined (a digital
    controller's knots split the integration, not the modes)."""
    out: list = []
    for a, b, _, m in segments:
        if out and out[-1][2] == m and out[-1][1] == a:
            out[-1] = (out[-1][0], float(b), out[-1][2])
        else:
            out.append((float(a), float(b), dict(m)))
    return tuple(out)


def piecewise_dense(segments, nq: int):
    """``t -> (q (nq,), v (nv,))`` over the segments ``(t_a, t_b, solve_ivp dense output, modes)``;
    at an event time the state after the event.  ``None`` when there is no segment."""
    if not segments:
        return None

    def dense(t):
        a, b, sol, _ = next((s for s in reversed(segments) if s[0] <= t <= s[1]), segments[-1])
        y = sol(min(max(t, a), b))
        return normalize_configuration(y[:nq]), np.array(y[nq:], float)

    return dense


__all__ = ["EventResult", "ModeChange", "piecewise_dense"]
