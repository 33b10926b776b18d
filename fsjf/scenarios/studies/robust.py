"""Monte Carlo robustness of the passive-joint controllers on perturbed plants.

For a ``kind = "pd"`` scenario (e.g. ``pd-regulate``) every controller is designed on the
NOMINAL robot (the scenario's) and run closed loop on a PLANT drawn around it
(:mod:`fsjf.robot.perturbation`) under a bounded disturbance (:mod:`fsjf.sim.disturbance`):

- ``pd``: eq 82, exact form (:class:`~fsjf.motion.passive_pd.PassivePD`), built exactly as
  ``fsjf run`` builds it;
- ``smc``: boundary-layer sliding-mode control (:mod:`fsjf.motion.sliding_mode`), with
  ``lam = k = kd/2`` and ``phi = lam * band / 2`` from the scenario, and its switching gain
  from the uncertainty (:func:`smc_design`).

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

#: The passive-joint controllers (``kind = "pd"`` scenarios) and the task controllers (``kind = "plan"``).
PASSIVE_CONTROLLERS = ("pd", "smc")
CONTROLLERS = PASSIVE_CONTROLLERS + TASK_CONTROLLERS
#: Largest slope K/phi of the SMC's boundary layer [1/s] (Slotine's balance ``phi = K / bandwidth``):
#: the bandwidth of the passive-acceleration loop that actuators (and this explicit integrator)
#: can follow; a thinner layer would be a high-gain loop.
BANDWIDTH = 25.0
#: Plants drawn (from a seed stream of their own) to estimate the SMC's gain error.
DESIGN_SAMPLES = 16
#: The SMC's null-space damping d = NULL_SPACE_DAMPING_PER_LAM * lam [1/s] (:func:`smc_design`).
NULL_SPACE_DAMPING_PER_LAM = 2.0
#: What :func:`smc_design`'s ``nominal_boundary_layer_error_deg`` is (one line, for the reports).
NOMINAL_BOUND_MEANING = (
    "phi/lambda [deg]: the final passive error the boundary layer enforces while the sliding condition "
    "holds, i.e. on plants whose passive gain error and unmodelled passive acceleration stay within "
    "gain_error and disturbance_accel, estimated at q0 on the nominal model (disturbance_accel covers the "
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


def smc_design(study: RobustStudy) -> dict:
    """The SMC's gains for ``study`` (:mod:`fsjf.motion.sliding_mode`'s design rule), at q0.

    - ``lam, k, boundary_layer`` from the scenario (:func:`smc_from_pd_gains`);
    - ``gain_error`` eps: the largest ``|G - 1|`` over :data:`DESIGN_SAMPLES` plants drawn
      from the uncertainty (a seed stream apart from the trials'), where G is the plant's
      passive acceleration per unit of commanded passive acceleration at (q0, v = 0),
      times 1.1 as a margin; capped at 0.95;
    - ``switching_gain = D + eta`` with D the largest passive acceleration the disturbance
      bounds can cause at q0 (``sum_j |M^-1[P, j]| b_j`` on the nominal model, base force
      and moment bounds times sqrt(3) for the change of axes, times ``1/(1 - mass)``) and
      ``eta = D`` (a factor 2), at least ``1e-4`` rad/s^2;
    - ``boundary_layer`` phi: the scenario's ``lam * band / 2``, widened to
      ``K / (1 - eps) / BANDWIDTH`` when that is larger, so the loop gain inside the layer
      stays below :data:`BANDWIDTH`; ``nominal_boundary_layer_error_deg = phi / lam`` is the
      final error the layer enforces while the sliding condition holds (above the band when
      the uncertainty is too large for it): :data:`NOMINAL_BOUND_MEANING`;
    - ``null_space_damping`` d [1/s]: eq 78's ``zeta = -d thetadot_A``, the scenario's
      ``[pd] null_space_damping`` where it gives one, else ``2 lam`` (the sliding surface's
      own rate, :data:`NULL_SPACE_DAMPING_PER_LAM`).  The passive rows leave the active
      joints a self-motion (5 of 6 dimensions for one passive joint) that the sliding law
      neither sees nor controls; on a perturbed plant the model error excites it, and
      undamped it carries the arm into near-singular states where the law's torques grow
      without bound (measured on the 100 kg base: 7 of 10 trials stopped at 1e7 N m).

    The bounds are estimated at the initial state, not proven along the run, and D covers the
    disturbance only: the model's error in the velocity terms (C_PA) and in what the
    null-space term does to the plant's passive row are in no bound.  So phi/lambda is no
    guarantee.  Measured (pd-regulate, U = 0.2, 50 kg payload, seed 3, Table 2 base):
    eps = 0.37 covers the plant's passive gain along trials 0 and 3 (|G - 1| <= 0.19,
    sampled every 5 s), but with D = 0 the switching gain is its 1e-4 rad/s^2 floor, while
    the unmodelled passive acceleration there reaches 1.3e-3 and 2.2e-3 rad/s^2 (5-7e-4
    after 30 s, an active joint still turning at 0.2 rad/s); s stays 3-6 phi outside the
    layer, and the trials end at 0.193 and 0.174 deg against phi/lambda = 0.05 deg.
    """
    robot, partition, q0 = study.nominal()
    gains = smc_from_pd_gains(study.scenario.pd["kd"], study.band_rad)
    v0 = np.zeros(robot.nv)
    unit = np.full(len(partition.passive), 1e-2)
    gain_errors = [0.0]
    if not study.uncertainty.is_zero:
        rng = np.random.default_rng(np.random.SeedSequence(study.seed, spawn_key=(2**32,)))
        zero = np.zeros(robot.nv)
        _, tau = active_for_passive_acceleration(
            robot, partition, "exact", None, 0.0, q0, v0, lambda t, q, v: unit
        )
        zero[partition.active_indices] = tau
        for _ in range(DESIGN_SAMPLES):
            plant = perturb_robot(robot, study.uncertainty, rng)
            got = pin.aba(plant.model, plant.data, q0, v0, zero)[partition.passive_indices]
            gain_errors.append(float(np.max(np.abs(got / unit - 1.0))))
    eps = min(0.95, 1.1 * max(gain_errors))
    bounds, inverse_mass = disturbance_reach(robot, study.disturbance, q0)
    rows = inverse_mass[partition.passive_indices]
    accel = float(np.max(np.abs(rows) @ bounds)) / (1.0 - study.uncertainty.mass)
    switching = max(2.0 * accel, 1e-4)
    layer = max(gains["boundary_layer"], switching / (1.0 - eps) / BANDWIDTH)
    return {
        **gains,
        "boundary_layer": layer,
        "gain_error": eps,
        "switching_gain": switching,
        "disturbance_accel": accel,
        "bandwidth_per_s": BANDWIDTH,
        "nominal_boundary_layer_error_deg": math.degrees(layer / gains["lam"]),
        "null_space_damping": study.scenario.pd.get("null_space_damping", 0.0)
        or NULL_SPACE_DAMPING_PER_LAM * gains["lam"],
    }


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
