"""Monte Carlo robustness of the passive-joint controllers on perturbed plants.

For a ``kind = "pd"`` scenario (e.g. ``pd-regulate``) every controller is designed on the
NOMINAL robot (the scenario's) and run closed loop on a PLANT drawn around it
(:mod:`fsjf.robot.perturbation`) under a bounded disturbance (:mod:`fsjf.sim.disturbance`):

- ``pd``: eq 82, exact form (:class:`~fsjf.motion.passive_pd.PassivePD`), built exactly as
  ``fsjf run`` builds it;
- ``smc``: boundary-layer sliding-mode control (:mod:`fsjf.motion.sliding_mode`), designed by
  :func:`smc_design` over the configurations of the nominal closed loop: its switching gain
  from the uncertainty and the disturbance, lambda raised from the scenario's ``kd/2`` until
  its layer error is within half the band (at most :data:`LAMBDA_MAX`), and its null-space
  damping from the self-motion the disturbance can drive.

For a ``kind = "plan"`` scenario (an ee task) the controllers are ``task-pd`` (built as
``fsjf run --planner task-pd`` builds it) and ``task-smc`` (its sliding-mode counterpart),
judged by every ``[targets]`` entry and the joint limits under the plant
(:mod:`fsjf.scenarios.studies.robust_task`); their settling time is not measured (``None``).

Trial ``i`` draws its plant and its disturbance from ``SeedSequence(seed).spawn(trials)[i]``
(the same plant for every controller: a paired comparison), so a trial's result does not
depend on where or in which order it ran: bit-identical for any job count.  A trial is
judged under the plant's physics: ``task_met`` when the run completed and every passive
joint ends within the scenario's ``settle_band_deg`` of its target.  With zero uncertainty
and no disturbance a ``pd`` trial is the very computation of ``fsjf run`` (same functions,
same arguments, plus :func:`joint_rate_guard`, which changes nothing until it stops a
diverging trial), so it reproduces its ``physics.q`` bit for bit.

Per trial: final error [deg], settling time into the band [s], peak active torque [N m],
chattering = total variation of the active torques per second, ``sum_k sum_j |tau_j(t_k+1)
- tau_j(t_k)| / T`` [N m/s] over the 30 Hz output samples.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pinocchio as pin

from fsjf.analysis.executors import progress_bar, run_tasks
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, ScenarioError
from fsjf.motion.passive_pd import (
    PassivePD,
    active_for_passive_acceleration,
    constant_reference,
)
from fsjf.motion.sliding_mode import (
    PassiveSlidingMode,
    layer_for_band,
    self_motion_damping,
    settling_bound,
    smc_from_pd_gains,
)
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot
from fsjf.scenarios.joint_inputs import initial_configuration, passive_targets_si
from fsjf.scenarios.runner import scenario_robot
from fsjf.scenarios.spec import Scenario
from fsjf.scenarios.studies.robust_identify import (
    IDENTIFIED,
    design_study_excitation,
    identified_trial_physics,
)
from fsjf.scenarios.studies.robust_task import (
    TASK_CONTROLLERS,
    build_task_controller,
    disturbance_reach,
    task_smc_design,
    task_trial_metrics,
)
from fsjf.scenarios.studies.robust_trial import (
    MAX_JOINT_RATE_RAD_S,
    closed_loop,
    joint_rate_guard,
    trial_metrics,
)
from fsjf.sim.disturbance import DisturbanceBounds, draw_disturbance
from fsjf.sim.simulate import simulate_torque

#: The passive-joint controllers (``kind = "pd"`` scenarios) and the task controllers (``kind = "plan"``).
PASSIVE_CONTROLLERS = ("pd", "smc")
CONTROLLERS = PASSIVE_CONTROLLERS + TASK_CONTROLLERS
#: Largest slope K/phi of the SMC's boundary layer [1/s] (Slotine's balance ``phi = K / bandwidth``):
#: the bandwidth of the passive-acceleration loop that actuators (and this explicit integrator)
#: can follow; a thinner layer would be a high-gain loop.
BANDWIDTH = 25.0
#: Plants drawn (from a seed stream of their own) to estimate the SMC's gain error.
DESIGN_SAMPLES = 16
#: The SMC's least null-space damping d = NULL_SPACE_DAMPING_PER_LAM * lam [1/s] (:func:`smc_design`).
NULL_SPACE_DAMPING_PER_LAM = 2.0
#: The rate [rad/s] below which the SMC's null-space damping keeps the self-motion the
#: disturbance drives (:func:`~fsjf.motion.sliding_mode.self_motion_damping`): about what the
#: task itself needs (pd-regulate's active joints: <= 0.5 rad/s), 1/12 of the trials' guard.
SELF_MOTION_RATE_RAD_S = 0.5
#: Largest lambda [1/s] the SMC's design may raise to (:func:`smc_design`): a tenth of
#: :data:`BANDWIDTH`, so the error filter stays 10x slower than the loop inside the layer
#: (measured: lambda = 5 /s, light base, U = 0.2, 20 kg, 0.5 N m, diverged within 1 s).
LAMBDA_MAX = BANDWIDTH / 10.0
#: Sample period [s] and tolerance of the nominal closed loop over which :func:`smc_design`
#: estimates its bounds (only the configurations are used).
DESIGN_PERIOD_S, DESIGN_TOL = 1.0, 1e-7
#: What :func:`smc_design`'s ``nominal_boundary_layer_error_deg`` is (one line, for the reports).
NOMINAL_BOUND_MEANING = (
    "phi/lambda [deg]: the final passive error the boundary layer enforces while the sliding condition "
    "holds, i.e. on plants whose passive gain error and unmodelled passive acceleration stay within "
    "gain_error and disturbance_accel, sampled along the nominal closed loop (disturbance_accel covers the "
    "disturbance bounds only, not the model's error in the velocity terms); not a guarantee: "
    "trials_outside_nominal_bound counts the completed trials that end beyond it"
)
#: The key of phi/lambda [deg] in robust.json files written before it was renamed.
OLD_BOUND_KEY = "guaranteed_error_deg"


def nominal_bound_deg(design: dict | None) -> float | None:
    """phi/lambda [deg] of an SMC ``design`` (:func:`smc_design`, or an older robust.json's
    ``smc_design`` that named it ``guaranteed_error_deg``); ``None`` when it has none (no smc,
    or task-smc's per-block design)."""
    if not design:
        return None
    value = design.get("nominal_boundary_layer_error_deg", design.get(OLD_BOUND_KEY))
    return None if value is None else float(value)


@dataclasses.dataclass(frozen=True)
class RobustStudy:
    """What to run: the scenario, its robot, the uncertainty, the disturbance, the trials.

    ``base`` is ``load_robot``'s base keywords (replacing the scenario's, as in ``fsjf run``).
    ``identify`` adds each controller run on the model identified from an excitation of the
    trial's plant (:mod:`fsjf.scenarios.studies.robust_identify`), with telemetry noise
    ``identify_noise_rad`` (std on angles [rad] and rates [rad/s, m/s]) and the excitation's
    ``excitation`` settings (an :class:`~fsjf.scenarios.studies.identification.ExcitationSettings`,
    default its defaults).
    """

    scenario: Scenario
    uncertainty: PlantUncertainty
    disturbance: DisturbanceBounds
    trials: int
    seed: int = 0
    controllers: tuple[str, ...] = PASSIVE_CONTROLLERS
    robot_path: str | None = None
    ee_frame: str | None = None
    base: dict | None = None
    identify: bool = False
    identify_noise_rad: float = 0.0
    excitation: object = None

    def __post_init__(self) -> None:
        if isinstance(self.trials, bool) or not isinstance(self.trials, (int, np.integer)) or self.trials < 1:
            raise InvalidArgumentError("trials", self.trials, "an integer >= 1")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidArgumentError("seed", self.seed, "an integer >= 0")
        if not self.controllers:
            raise InvalidArgumentError("controllers", "", ", ".join(CONTROLLERS))
        for name in self.controllers:
            if name not in CONTROLLERS:
                raise InvalidArgumentError("controller", name, ", ".join(CONTROLLERS))
        kind = self.scenario.kind
        wrong = [c for c in self.controllers if (c in TASK_CONTROLLERS) != (kind == "plan")]
        if kind not in ("pd", "plan") or wrong:
            allowed = ", ".join(TASK_CONTROLLERS if kind == "plan" else PASSIVE_CONTROLLERS)
            raise ScenarioError(
                f"scenario {self.scenario.name}: kind {kind!r}; controller {', '.join(wrong) or '-'} "
                f"needs kind = {'pd' if kind == 'plan' else 'plan'} (for kind = {kind!r}: {allowed})"
            )
        if self.identify and kind != "pd":
            raise ScenarioError(
                f"scenario {self.scenario.name}: kind {kind!r}; identify runs the passive-joint controllers "
                "(kind = 'pd') on an identified model"
            )
        noise = self.identify_noise_rad
        if (
            isinstance(noise, bool)
            or not isinstance(noise, (int, float))
            or not (math.isfinite(noise) and noise >= 0)
        ):
            raise InvalidArgumentError("identify_noise_rad", noise, "a noise std >= 0 (rad, rad/s, m/s)")

    @property
    def kinds(self) -> tuple[str, ...]:
        """The controllers run: ``controllers``, then with ``identify`` each one on the identified
        model (``"pd+id"``, ``"smc+id"``; :mod:`fsjf.scenarios.studies.robust_identify`)."""
        return self.controllers + (tuple(c + IDENTIFIED for c in self.controllers) if self.identify else ())

    def nominal(self):
        """(robot, partition, q0) of the nominal system (a fresh robot, own ``data``)."""
        robot = scenario_robot(self.scenario, self.robot_path, self.ee_frame, self.base)
        partition = Partition.for_robot(robot, self.scenario.passive)
        return robot, partition, initial_configuration(robot, self.scenario)

    def draw_trial(self, trial: int) -> tuple:
        """(robot, partition, q0, plant, disturbance) of trial ``trial``: the nominal system and
        the plant and disturbance (``None`` when zero) drawn from the trial's seeds."""
        robot, partition, q0 = self.nominal()
        plant_rng, disturbance_rng = self.trial_rngs(trial)
        plant = perturb_robot(robot, self.uncertainty, plant_rng)
        disturbance = None
        if not self.disturbance.is_zero:
            disturbance = draw_disturbance(plant, self.disturbance, disturbance_rng)
        return robot, partition, q0, plant, disturbance

    def trial_rngs(self, trial: int) -> tuple[np.random.Generator, np.random.Generator]:
        """(plant rng, disturbance rng) of trial ``trial`` (0-based)."""
        plant, disturbance = np.random.SeedSequence(self.seed, spawn_key=(int(trial),)).spawn(2)
        return np.random.default_rng(plant), np.random.default_rng(disturbance)

    @property
    def band_rad(self) -> float:
        return math.radians(self.scenario.pd["settle_band_deg"])


def _design_states(study: RobustStudy, partition: Partition, q0, design: dict) -> list:
    """q0 and the configurations of the nominal closed loop under ``design`` (the nominal
    robot as plant, no disturbance, stopped by :func:`joint_rate_guard` only, so the design
    is deterministic), every :data:`DESIGN_PERIOD_S`: about where the trials go."""
    plant, controller_robot = study.nominal()[0], study.nominal()[0]
    controller = build_controller("smc", controller_robot, partition, study.scenario, design)
    duration = study.scenario.duration_s
    options = {"rtol": DESIGN_TOL, "atol": DESIGN_TOL, "stop": joint_rate_guard}
    samples = np.arange(0.0, duration + 1e-9, DESIGN_PERIOD_S)
    run = simulate_torque(
        plant, partition, q0, np.zeros(plant.nv), (0.0, duration), controller, t_eval=samples, **options
    )
    return [q0, *run.q[1:]]


def _reach(study: RobustStudy, robot, partition: Partition, states, plants) -> tuple[float, float, float]:
    """(max |G - 1|, D [rad/s^2], A [rad/s^2]) over ``states`` (v = 0): G the passive
    acceleration of each of ``plants`` per unit commanded on the nominal ``robot``; D and A
    the largest passive and active joint accelerations the disturbance bounds can cause."""
    passive, active = partition.passive_indices, partition.active_indices
    unit = np.full(len(partition.passive), 1e-2)
    v0 = np.zeros(robot.nv)
    gain_error, passive_reach, active_reach = 0.0, 0.0, 0.0
    for q in states:
        if plants:
            _, tau = active_for_passive_acceleration(
                robot, partition, "exact", None, 0.0, q, v0, lambda t, q, v: unit
            )
            command = np.zeros(robot.nv)
            command[active] = tau
            for plant in plants:
                got = pin.aba(plant.model, plant.data, q, v0, command)[passive]
                gain_error = max(gain_error, float(np.max(np.abs(got / unit - 1.0))))
        bounds, inverse_mass = disturbance_reach(robot, study.disturbance, q)
        passive_reach = max(passive_reach, float(np.max(np.abs(inverse_mass[passive]) @ bounds)))
        active_reach = max(active_reach, float(np.max(np.abs(inverse_mass[active]) @ bounds)))
    scale = 1.0 / (1.0 - study.uncertainty.mass)
    return gain_error, passive_reach * scale, active_reach * scale


def _gains(study: RobustStudy, reach: tuple[float, float, float], states: int, e0: float) -> dict:
    """The design of :func:`smc_design` from ``_reach``'s numbers over ``states`` configurations,
    for the initial passive error ``e0`` [rad] (from rest)."""
    gain_error, accel, active_accel = reach
    gains = smc_from_pd_gains(study.scenario.pd["kd"], study.band_rad)
    eps = min(0.95, 1.1 * gain_error)
    switching = max(2.0 * accel, 1e-4)
    band = study.band_rad
    layer = layer_for_band(gains["lam"], gains["k"], switching, eps, band, BANDWIDTH, LAMBDA_MAX)
    lam, phi = layer["lam"], layer["boundary_layer"]
    settle = settling_bound(e0, 0.0, lam, layer["k"], switching - accel, phi, band)
    exact_model = study.uncertainty.is_zero  # else D does not bound the error in C_PA
    floor = NULL_SPACE_DAMPING_PER_LAM * lam
    damping = (
        study.scenario.pd.get("null_space_damping", 0.0)
        or self_motion_damping(active_accel, SELF_MOTION_RATE_RAD_S, floor, BANDWIDTH)[0]
    )
    return {
        **gains,
        **layer,
        "band_covered": layer["band_covered"] and settle <= study.scenario.duration_s and exact_model,
        "settling_bound_s": settle if math.isfinite(settle) else None,
        "gain_error": eps,
        "switching_gain": switching,
        "disturbance_accel": accel,
        "bandwidth_per_s": BANDWIDTH,
        "nominal_boundary_layer_error_deg": math.degrees(phi / lam),
        "null_space_damping": damping,
        "self_motion_accel": active_accel,
        "self_motion_rate_bound_rad_s": active_accel / damping,
        "design_states": int(states),
    }


def smc_design(study: RobustStudy) -> dict:
    """The SMC's gains for ``study`` (:mod:`fsjf.motion.sliding_mode`'s design rule), estimated
    over the configurations the nominal closed loop visits (:func:`_design_states`: a first
    design at q0 alone is run on the nominal robot, its samples every :data:`DESIGN_PERIOD_S`
    and q0 give the final design; each at v = 0).

    - ``gain_error`` eps: the largest ``|G - 1|`` over those configurations and
      :data:`DESIGN_SAMPLES` plants drawn from the uncertainty (a seed stream apart from the
      trials'), G the plant's passive acceleration per unit commanded on the nominal model,
      times 1.1 as a margin; capped at 0.95;
    - ``switching_gain = D + eta`` with D (``disturbance_accel``) the largest passive
      acceleration the disturbance bounds can cause there (``sum_j |M^-1[P, j]| b_j`` on the
      nominal model, base force and moment bounds times sqrt(3) for the change of axes, times
      ``1/(1 - mass)``) and ``eta = D`` (a factor 2), at least ``1e-4`` rad/s^2;
    - ``lam``, ``k`` and ``boundary_layer`` phi from :func:`layer_for_band`: the scenario's
      ``lam = k = kd/2``, lam raised when needed and at most :data:`LAMBDA_MAX` (k lowered
      to keep ``k lam``) so that ``phi/lam <= band/2`` with ``K/((1 - eps) phi) <= BANDWIDTH``;
      ``settling_bound_s`` from :func:`settling_bound` (from rest at q0); ``band_covered``
      (the claim): both held, the bound is within the scenario's duration and the model is
      exact (no uncertainty: D then bounds every unmodelled acceleration, sampled); phi/lam
      is ``nominal_boundary_layer_error_deg`` (:data:`NOMINAL_BOUND_MEANING`);
    - ``null_space_damping`` d [1/s]: eq 78's ``zeta = -d thetadot_A``, the scenario's
      ``[pd] null_space_damping`` where it gives one, else :func:`self_motion_damping`: A /
      :data:`SELF_MOTION_RATE_RAD_S` within ``[2 lam, BANDWIDTH]``, A (``self_motion_accel``)
      the largest active joint acceleration the disturbance bounds can cause, so a joint the
      passive rows do not see turns at most ``self_motion_rate_bound_rad_s = A/d``.  Measured
      (light base, 0.5 N m, seed 1): with d = 0.5 /s the wrist roll (joint 7, A = 9.4
      rad/s^2) passed the 2 pi rad/s guard in 5 of 20 trials (passive errors 0.003-2 deg).

    The bounds are sampled, not proven, and D covers the disturbance only, not the model's
    error in the velocity terms (C_PA): on perturbed plants phi/lambda is no guarantee (Table
    2 base, U = 0.2, 50 kg payload, seed 3: trials end at 0.19 and 0.17 deg against 0.05 deg).
    """
    robot, partition, q0 = study.nominal()
    plants = []
    if not study.uncertainty.is_zero:
        rng = np.random.default_rng(np.random.SeedSequence(study.seed, spawn_key=(2**32,)))
        plants = [perturb_robot(robot, study.uncertainty, rng) for _ in range(DESIGN_SAMPLES)]
    theta0 = q0[[robot.q_index(j) for j in partition.passive]]
    e0 = float(np.max(np.abs(passive_targets_si(robot, study.scenario) - theta0)))
    first = _gains(study, _reach(study, robot, partition, [q0], plants), 1, e0)
    states = _design_states(study, partition, q0, first)
    return _gains(study, _reach(study, robot, partition, states, plants), len(states), e0)


def build_controller(kind: str, robot, partition: Partition, scenario: Scenario, design: dict | None):
    """The controller ``kind`` on the nominal ``robot`` (``pd`` as ``fsjf run --planner exact`` builds it;
    ``smc`` from ``design``, :func:`smc_design`, its null-space damping included)."""
    reference = constant_reference(passive_targets_si(robot, scenario))
    null_damping = scenario.pd.get("null_space_damping", 0.0)
    if kind == "smc":
        null_damping = design.get("null_space_damping", null_damping)
    active = partition.active_indices
    null_space = None if null_damping == 0.0 else (lambda t, q, v: -null_damping * v[active])
    if kind == "pd":
        kp, kd = scenario.pd["kp"], scenario.pd["kd"]
        return PassivePD(robot, partition, reference, kp=kp, kd=kd, form="exact", null_space=null_space)
    design = {k: design[k] for k in ("lam", "k", "switching_gain", "boundary_layer", "gain_error")}
    return PassiveSlidingMode(robot, partition, reference, null_space=null_space, **design)


def trial_physics(study: RobustStudy, kind: str, trial: int, design: dict | None):
    """(physics, plant, partition) of trial ``trial`` of controller ``kind``: the plant and
    disturbance drawn from the trial's seeds, the controller built on the nominal robot."""
    robot, partition, q0, plant, disturbance = study.draw_trial(trial)
    if kind in TASK_CONTROLLERS:
        controller = build_task_controller(kind, robot, partition, study.scenario, q0, design)
    else:
        controller = build_controller(kind, robot, partition, study.scenario, design)
    return closed_loop(plant, partition, q0, study.scenario, controller, disturbance), plant, partition


def run_trial(task: tuple) -> dict:
    """One trial ``(study, controller, trial, design, excitation)``: draw the plant and
    disturbance, (excite and identify for a ``"+id"`` controller), run, judge."""
    study, kind, trial, design, excitation = task
    start = time.perf_counter()
    extra = {}
    if kind.endswith(IDENTIFIED):
        physics, plant, partition, extra = identified_trial_physics(
            study, kind, trial, design, excitation, closed_loop=closed_loop, build=build_controller
        )
    else:
        physics, plant, partition = trial_physics(study, kind, trial, design)
    metrics = trial_metrics(physics, plant, partition, study.scenario)
    if kind in TASK_CONTROLLERS:
        metrics.update(
            task_trial_metrics(
                physics, plant, partition, study.scenario, study.nominal()[2], metrics["completed"]
            )
        )
    return {
        "controller": kind,
        "trial": int(trial),
        "plant_mass_kg": plant.total_mass_kg(),
        **metrics,
        **extra,
        "wall_s": time.perf_counter() - start,
    }


def run_study(study: RobustStudy, *, executor=None, jobs: int | None = 1, progress: bool = False) -> dict:
    """Every trial of every controller (on ``executor`` or ``jobs`` local processes, see
    :func:`fsjf.analysis.executors.run_tasks`; a tqdm bar on stderr with ``progress``).

    Returns ``{"design": smc gains or None, "trials": [per-trial dicts, controller-major,
    trial order]}``; everything but ``wall_s`` is bit-identical for any executor.
    """
    design = smc_design(study) if "smc" in study.controllers else None
    if "task-smc" in study.controllers:
        robot, partition, q0 = study.nominal()
        rng = np.random.default_rng(np.random.SeedSequence(study.seed, spawn_key=(2**32,)))
        design = task_smc_design(study, robot, partition, q0, rng, DESIGN_SAMPLES, BANDWIDTH)
    excitation = None
    if study.identify:
        excitation, condition = design_study_excitation(study, study.excitation)
    tasks = [(study, kind, i, design, excitation) for kind in study.kinds for i in range(study.trials)]
    with progress_bar(len(tasks), progress, "trials") as bar:
        bar.unit = "trial"
        results = run_tasks(tasks, run_trial, executor=executor, jobs=jobs, progress=lambda _: bar.update())
    out = {"design": design, "trials": results}
    if excitation is not None:
        out["excitation"] = {
            "duration_s": excitation.duration_s,
            "harmonics": excitation.harmonics,
            "joints": list(excitation.joints),
            "condition_number": condition,
        }
    return out


__all__ = [
    "CONTROLLERS",
    "MAX_JOINT_RATE_RAD_S",
    "NOMINAL_BOUND_MEANING",
    "PASSIVE_CONTROLLERS",
    "RobustStudy",
    "build_controller",
    "closed_loop",
    "joint_rate_guard",
    "nominal_bound_deg",
    "run_study",
    "run_trial",
    "smc_design",
    "trial_metrics",
    "trial_physics",
]
