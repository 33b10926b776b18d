"""Robust trials with identification first: excite, identify, then control with the estimate.

``fsjf robust NAME --identify`` runs every passive-joint controller twice on the same plants
and disturbances (a paired comparison): as designed on the nominal model (``pd``, ``smc``), and
on the model identified from an excitation of that trial's plant (``pd+id``, ``smc+id``):

1. the excitation (designed once per study on the nominal model, :func:`design_study_excitation`)
   runs on the trial's plant from rest at q0, the failed joints free, under the joint-torque
   part of the trial's disturbance (internal: the momentum stays zero) but with its base
   wrench off: the manoeuvre is flown with the thrusters inhibited, because its premise is
   zero external wrench.  Measured (``python scripts/identify_arm.py`` conditions, 2 trials of
   the study's draws): with the study's 0.5 N / 0.5 N m base wrench on during the excitation,
   the identified joint-space ``M^-1`` was off by 710 % and 1260 % and not positive definite;
   with the joint torques alone, 2.9 % and 5.1 %, as without any disturbance (3.0 %, 5.0 %);
2. its telemetry is identified with every parameter but the base's mass unknown
   (:func:`fsjf.scenarios.studies.identification.identify_run`, ``unknown="all"``): the base's
   mass is told, as the spacecraft's mass is known from its propellant budget; it fixes the scale;
3. the controller is built on the identified model (``with_parameters(..., physical=False)``:
   it reproduces M(q), :mod:`fsjf.identify.combinations`), with the study's own design, and runs
   the task from the state where the excitation ended, for the scenario's duration, with the
   disturbance running on.

The excitation's cost is reported per trial: its duration, the base's turn at its end and its
largest on the way, the base's displacement, the passive joints' excursion and the peak torque.
The identified model's mass matrix is checked positive definite at the task's start
(``identification.positive_definite``); where it is not, no controller is built on it (its
computed torques reach 1e187 N m on the 6 s test excitation of ``tests``): the task is not
run, the trial is not met, and the report counts it (``not_positive_definite``).  The telemetry noise has its own seed stream, so results
are bit-identical for any job count.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin

from fsjf.identify.regressor import parameter_vector, with_parameters
from fsjf.robot.state import base_rotation, rotation_angle_rad
from fsjf.scenarios.studies.identification import (
    ExcitationSettings,
    IdentificationSettings,
    design_excitation,
    identify_run,
    run_excitation,
)
from fsjf.sim.results import SimulationResult

#: The suffix of a controller run on the identified model.
IDENTIFIED = "+id"
#: The seed stream of a trial's telemetry noise: ``SeedSequence(seed, spawn_key=(trial, 2))``
#: (the trial's plant and disturbance use the keys (trial, 0) and (trial, 1)).
NOISE_STREAM = 2


#: The message of a trial whose identified model is unusable.
NOT_POSITIVE = "the identified mass matrix is not positive definite at the task's start: no controller built"


def _not_run(excited, message: str) -> SimulationResult:
    """A failed result holding the excitation's end state alone: the task was not run."""
    return SimulationResult(
        t=np.zeros(1), q=excited.q[-1:].copy(), v=excited.v[-1:].copy(), tau=np.zeros((1, excited.v.shape[1])),
        status=-1, message=message, metadata={"nfev": 0},
    )  # fmt: skip


def base_kind(kind: str) -> str:
    """``"smc+id"`` -> ``"smc"``; a plain kind unchanged."""
    return kind[: -len(IDENTIFIED)] if kind.endswith(IDENTIFIED) else kind


def design_study_excitation(study, settings: ExcitationSettings | None = None):
    """(excitation, condition number) for ``study``'s nominal system, every column but the
    base's mass unknown (:func:`~fsjf.scenarios.studies.identification.design_excitation`;
    default :class:`~fsjf.scenarios.studies.identification.ExcitationSettings`)."""
    settings = ExcitationSettings() if settings is None else settings
    robot, partition, q0 = study.nominal()
    columns = np.arange(1, parameter_vector(robot).size)
    return design_excitation(robot, partition, q0, columns, settings)


def _internal(disturbance):
    """The joint-torque part of a disturbance (its base wrench off), or ``None``."""
    if disturbance is None:
        return None
    return lambda t, q, v=None: np.concatenate([np.zeros(6), disturbance.joint_torque(t)])


def _shifted(disturbance, offset_s: float):
    """The disturbance ``offset_s`` later: the task starts where the excitation ended."""
    if disturbance is None:
        return None
    return lambda t, q, v=None: disturbance(t + offset_s, q, v)


def identified_trial_physics(study, kind: str, trial: int, design, excitation, *, closed_loop, build):
    """(physics, plant, partition, extra) of trial ``trial`` of ``kind`` (``"pd+id"`` ...): the
    module docstring's three steps; ``closed_loop`` and ``build`` are the study's
    (:func:`fsjf.scenarios.studies.robust.closed_loop`, :func:`~fsjf.scenarios.studies.robust.build_controller`).
    ``extra`` holds the excitation's cost and the identification's numbers, JSON-ready."""
    robot, partition, q0, plant, disturbance = study.draw_trial(trial)
    start = time.perf_counter()
    excited = run_excitation(plant, partition, q0, excitation, robot, disturbance=_internal(disturbance))
    noise_seed = int(
        np.random.SeedSequence(study.seed, spawn_key=(int(trial), NOISE_STREAM)).generate_state(1)[0]
    )
    noise = study.identify_noise_rad
    settings = IdentificationSettings(
        unknown="all",
        angle_noise_rad=noise,
        rate_noise_rad_s=noise,
        seed=noise_seed,
        base_mass_kg=float(plant.model.inertias[1].mass),
    )
    found = identify_run(robot, excited, settings)
    model = with_parameters(robot, found.estimate.estimate, physical=False)
    mass = pin.crba(model.model, model.data, excited.q[-1])
    positive = bool(np.linalg.eigvalsh(np.triu(mass) + np.triu(mass, 1).T).min() > 0.0)
    identify_s = time.perf_counter() - start
    if positive:
        controller = build(base_kind(kind), model, partition, study.scenario, design)
        physics = closed_loop(
            plant, partition, excited.q[-1], study.scenario, controller,
            _shifted(disturbance, excitation.duration_s), v0=excited.v[-1],
        )  # fmt: skip
    else:
        physics = _not_run(excited, NOT_POSITIVE)
    start_rot = base_rotation(excited.q[0])
    turns = [rotation_angle_rad(start_rot, base_rotation(q)) for q in excited.q]
    passive = [robot.q_index(j) for j in partition.passive]
    extra = {
        "excitation": {
            "completed": bool(excited.success),
            "duration_s": excitation.duration_s,
            "base_turn_deg": math.degrees(turns[-1]),
            "base_peak_turn_deg": math.degrees(max(turns)),
            "base_displacement_m": float(np.linalg.norm(excited.q[-1, :3] - excited.q[0, :3])),
            "passive_excursion_deg": float(np.degrees(np.ptp(excited.q[:, passive], axis=0)).max())
            if passive
            else 0.0,
            "peak_torque_Nm": float(np.abs(excited.tau[:, partition.active_indices]).max()),
        },
        "identification": {
            "rank": int(found.estimate.rank),
            "positive_definite": positive,
            "residual_norm": found.estimate.residual_norm,
            "prior_residual_norm": found.estimate.prior_residual_norm,
            "excite_and_identify_wall_s": identify_s,
        },
    }
    return physics, plant, partition, extra


__all__ = ["IDENTIFIED", "base_kind", "design_study_excitation", "identified_trial_physics"]
