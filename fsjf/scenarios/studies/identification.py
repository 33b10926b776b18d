"""An identification experiment: design an excitation, run it under the physics, sample it.

1. **Design** (:func:`design_excitation`): ``candidates`` seeded draws of
   :func:`fsjf.identify.excitation.draw_excitation` are each simulated on the NOMINAL model
   (the only one the operator has), and the one whose regressor of the unknown parameters
   is best conditioned (:func:`regressor_condition`) is kept.
2. **Run** (:func:`run_excitation`): the chosen motion on the PLANT (the true, unknown
   parameters), tracked by :class:`~fsjf.identify.excitation.ExcitationTracker` built on
   the nominal model, the failed joints free, the base floating, with an optional
   disturbance; sampled on the telemetry grid.
3. **Telemetry** (:func:`momentum_samples`): the run sampled at ``rate_hz`` with seeded
   Gaussian noise on the joint angles [rad], the joint rates and the base angular rates
   [rad/s] (:func:`fsjf.diagnosis.telemetry.sample_telemetry`), and on the base linear
   velocity [m/s].  The momentum is zero in every frame, so the samples are expressed in
   the BASE frame (base pose set to the identity): the regressor needs no base attitude and
   no base position, which no sensor gives exactly.

Noise standard deviations here are in SI units (rad, rad/s, m/s); times [s].
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.diagnosis.telemetry import sample_telemetry
from fsjf.errors import InvalidArgumentError
from fsjf.identify.excitation import Excitation, ExcitationTracker, check_excitation, draw_excitation
from fsjf.identify.regressor import stacked_regressor
from fsjf.robot.model import Robot
from fsjf.sim.simulate import SimulationResult, simulate_torque
from fsjf.validation import check_gain, check_positive

#: Integration tolerance of the runs on the plant (the tolerance of ``fsjf run``).
RUN_TOL = 1e-10
#: Looser tolerance and sample rate [Hz] of the design's trial runs on the nominal model.
DESIGN_TOL = 1e-7
DESIGN_RATE_HZ = 10.0
#: The identity base pose (position, quaternion x y z w): samples in the base frame.
_IDENTITY_POSE = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ExcitationSettings:
    """How the excitation is drawn and chosen (:mod:`fsjf.identify.excitation`).

    Attributes:
        duration_s: T [s] > 0 (default 15).
        harmonics: H >= 1 cosine harmonics per joint (default 3).
        max_excursion_deg: largest excursion of a joint from its start [deg] (default 20).
        max_rate_rad_s: largest joint rate [rad/s] (default 0.05).
        candidates: seeded draws compared by their conditioning (default 6).
        seed: seed of the draws (default 0).
        kp [1/s^2], kd [1/s], inertia_floor_kg_m2 [kg m^2]: the tracker's gains (default 4, 4, 10;
            :class:`~fsjf.identify.excitation.ExcitationTracker`).
        rate_hz: telemetry rate [Hz] (default 100).
    """

    duration_s: float = 15.0
    harmonics: int = 3
    max_excursion_deg: float = 20.0
    max_rate_rad_s: float = 0.05
    candidates: int = 6
    seed: int = 0
    kp: float = 4.0
    kd: float = 4.0
    inertia_floor_kg_m2: float = 10.0
    rate_hz: float = 100.0

    def __post_init__(self) -> None:
        check_positive("duration_s", self.duration_s, "a duration > 0 s")
        check_positive("max_excursion_deg", self.max_excursion_deg, "an excursion > 0 deg")
        check_positive("max_rate_rad_s", self.max_rate_rad_s, "a rate > 0 rad/s")
        check_positive("rate_hz", self.rate_hz, "a sample rate > 0 Hz")
        check_gain("kp", self.kp)
        check_gain("kd", self.kd)
        check_gain("inertia_floor_kg_m2", self.inertia_floor_kg_m2)
        for name in ("harmonics", "candidates"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise InvalidArgumentError(name, value, "an integer >= 1")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidArgumentError("seed", self.seed, "an integer >= 0")


def telemetry_times(duration_s: float, rate_hz: float) -> np.ndarray:
    """(N,) the sample times ``j / rate_hz`` in [0, duration_s] [s]."""
    return np.arange(int(math.floor(duration_s * rate_hz + 1e-9)) + 1) / rate_hz


def run_excitation(
    plant: Robot,
    partition: Partition,
    q0,
    excitation: Excitation,
    model: Robot,
    *,
    settings: ExcitationSettings = ExcitationSettings(),
    disturbance=None,
    rtol: float = RUN_TOL,
    rate_hz: float | None = None,
) -> SimulationResult:
    """``excitation`` on ``plant`` from rest at ``q0`` (nq,), tracked through ``model``.

    Sampled at ``rate_hz`` (default ``settings.rate_hz``) so that telemetry needs no
    interpolation.  Raises InvalidArgumentError when the motion leaves the joint range or
    rate limits of ``plant`` (:func:`~fsjf.identify.excitation.check_excitation`).
    """
    check_excitation(plant, excitation)
    tracker = ExcitationTracker(
        model,
        partition,
        excitation,
        kp=settings.kp,
        kd=settings.kd,
        inertia_floor_kg_m2=settings.inertia_floor_kg_m2,
    )
    t_eval = telemetry_times(excitation.duration_s, settings.rate_hz if rate_hz is None else rate_hz)
    kwargs = {} if disturbance is None else {"disturbance": disturbance}
    return simulate_torque(
        plant,
        partition,
        q0,
        np.zeros(plant.nv),
        (0.0, excitation.duration_s),
        tracker,
        t_eval=t_eval,
        rtol=rtol,
        atol=rtol,
        **kwargs,
    )


def momentum_samples(
    run: SimulationResult,
    *,
    rate_hz: float,
    angle_noise_rad: float = 0.0,
    rate_noise_rad_s: float = 0.0,
    linear_rate_noise_m_s: float | None = None,
    seed: int | np.random.SeedSequence | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t (N,), q (N, nq), v (N, nv)): the run's telemetry in the BASE frame (module docstring).

    ``angle_noise_rad`` on the joint angles, ``rate_noise_rad_s`` on the joint rates and the
    base angular rates, ``linear_rate_noise_m_s`` (default: the rate noise's number) on the
    base linear velocity; standard deviations, seeded by ``seed``.
    """
    angle = check_gain("angle_noise_rad", angle_noise_rad)
    rate = check_gain("rate_noise_rad_s", rate_noise_rad_s)
    linear = (
        rate if linear_rate_noise_m_s is None else check_gain("linear_rate_noise_m_s", linear_rate_noise_m_s)
    )
    streams = np.random.SeedSequence(seed).spawn(2)
    telemetry = sample_telemetry(
        run.t,
        run.q,
        run.v,
        np.zeros_like(run.v) if run.tau_cmd is None else run.tau_cmd,
        rate_hz=rate_hz,
        angle_noise_deg=math.degrees(angle),
        rate_noise_deg_s=math.degrees(rate),
        seed=int(streams[0].generate_state(1)[0]),
    )
    q = np.array(telemetry.q)
    q[:, :7] = _IDENTITY_POSE
    v = np.array(telemetry.v)
    if linear:
        v[:, :3] += np.random.default_rng(streams[1]).normal(0.0, linear, v[:, :3].shape)
    return np.array(telemetry.t), q, v


def smoothed(t, q, v, *, cutoff_hz: float, trim_s: float | None = None):
    """(t, q, v) low-passed and trimmed: a zero-phase 4th-order Butterworth filter
    (``scipy.signal.sosfiltfilt``) of cutoff ``cutoff_hz`` [Hz] on the joint angles and on
    every rate, then ``trim_s`` [s] (default ``2 / cutoff_hz``) cut from both ends, where the
    filter's start-up distorts the samples (measured: the truth's momentum residual was
    0.19-0.46 N s in the first and last second against 0.006 in the middle).

    Why: noise on the rates enters the regressor itself (errors in variables), which biases
    least squares by the noise's variance; the excitation's content lies below its top
    harmonic ``H / T`` Hz, so a cutoff a few times above it keeps the motion and removes most
    of the noise.  Measured (20 kg payload, 100 kg base, 1e-4 noise on angles and rates): the
    payload's mass error fell from 61-162 % to 2-5 % (unweighted rows) and to 0.1-0.8 % with
    :func:`whitened` rows.
    """
    from scipy.signal import butter, sosfiltfilt

    t, q, v = np.asarray(t, dtype=float), np.array(q, dtype=float), np.array(v, dtype=float)
    rate_hz = 1.0 / float(np.median(np.diff(t)))
    cutoff = check_positive("cutoff_hz", cutoff_hz, f"a cutoff in (0, {rate_hz / 2:.4g}) Hz (below Nyquist)")
    if cutoff >= rate_hz / 2:
        raise InvalidArgumentError(
            "cutoff_hz", cutoff_hz, f"a cutoff in (0, {rate_hz / 2:.4g}) Hz (below Nyquist)"
        )
    trim = 2.0 / cutoff if trim_s is None else check_gain("trim_s", trim_s)
    keep = (t >= t[0] + trim) & (t <= t[-1] - trim)
    if keep.sum() < 2:
        raise InvalidArgumentError(
            "trim_s", trim, f"a trim that leaves samples of the {t[-1] - t[0]:.4g} s run"
        )
    sos = butter(4, cutoff, fs=rate_hz, output="sos")
    q[:, 7:] = sosfiltfilt(sos, q[:, 7:], axis=0)
    v = sosfiltfilt(sos, v, axis=0)
    return t[keep], q[keep], v[keep]


def whitened(robot: Robot, qs, y, noise_std_v=None) -> np.ndarray:
    """The stacked regressor ``y`` (6N, P) with each sample's 6 rows whitened by the momentum's
    noise covariance: generalized least squares.

    Rate noise ``dv`` (nv,) with standard deviations ``noise_std_v`` (nv,) (default all ones:
    the same number on every rate, m/s and rad/s) makes the momentum err by ``H(q) dv``, ``H``
    the base rows of the mass matrix of ``robot`` (the nominal model, base frame), with
    covariance ``S = H diag(std^2) H^T`` (6, 6).  Rows ``L^-1 y_k`` with ``S = L L^T`` weigh
    each sample's six equations by what its noise leaves of them: the angular rows about a
    base far from the arm's mass otherwise carry the noise of the whole arm's inertia.
    """
    qs = np.asarray(qs, dtype=float)
    y = np.asarray(y, dtype=float)
    std = np.ones(robot.nv) if noise_std_v is None else np.asarray(noise_std_v, dtype=float)
    data = robot.model.createData()
    h = np.empty((len(qs), 6, robot.nv))
    for k, q in enumerate(qs):
        pin.crba(robot.model, data, q)  # the upper triangle; the base rows are M[:6] = triu rows
        h[k] = np.triu(data.M)[:6]
    h[:, :, :6] += np.transpose(np.triu(h[:, :, :6], 1), (0, 2, 1))  # the base block's lower part
    low = np.linalg.cholesky(np.einsum("kij,j,klj->kil", h, std**2, h))
    blocks = y.reshape(len(qs), 6, -1)
    return np.linalg.solve(low, blocks).reshape(y.shape)


def regressor_condition(model, qs, vs, columns) -> float:
    """Condition number of the regressor's ``columns`` over the samples ``qs (N, nq), vs (N, nv)``,
    each column scaled to unit norm (so that masses and inertias compare); ``inf`` when a
    column is zero."""
    y = stacked_regressor(model, qs, vs)[:, np.asarray(columns)]
    norms = np.linalg.norm(y, axis=0)
    if np.any(norms == 0.0):
        return math.inf
    return float(np.linalg.cond(y / norms))


def design_excitation(
    robot: Robot, partition: Partition, q0, columns, settings: ExcitationSettings = ExcitationSettings()
) -> tuple[Excitation, float]:
    """(the best-conditioned of ``settings.candidates`` draws, its condition number) for the
    regressor ``columns`` (indices into :func:`~fsjf.identify.regressor.parameter_vector`),
    each draw simulated on the nominal ``robot`` (module docstring), without the tracker's
    inertia floor: on its own model computed torque is exact, and the floor only makes the loop
    stiff there (the wrist's nominal inertia is 0.05 kg m^2)."""
    rng = np.random.default_rng(settings.seed)
    best = None
    for _ in range(settings.candidates):
        excitation = draw_excitation(
            robot,
            partition,
            q0,
            rng,
            duration_s=settings.duration_s,
            harmonics=settings.harmonics,
            max_excursion_rad=math.radians(settings.max_excursion_deg),
            max_rate_rad_s=settings.max_rate_rad_s,
        )
        run = run_excitation(
            robot,
            partition,
            q0,
            excitation,
            robot,
            settings=dataclasses.replace(settings, inertia_floor_kg_m2=0.0),
            rtol=DESIGN_TOL,
            rate_hz=DESIGN_RATE_HZ,
        )
        if not run.success:
            continue
        q = np.array(run.q)
        q[:, :7] = _IDENTITY_POSE
        condition = regressor_condition(robot.model, q, run.v, columns)
        if best is None or condition < best[1]:
            best = (excitation, condition)
    if best is None:
        raise InvalidArgumentError("excitation", "every candidate", "a motion whose simulation completes")
    if not math.isfinite(best[1]):
        raise InvalidArgumentError(
            "duration_s",
            settings.duration_s,
            f"an excitation long enough to excite the parameters (sampled at {DESIGN_RATE_HZ:g} Hz in the "
            "design, it left a column of the regressor zero)",
        )
    return best


#: What :class:`IdentificationSettings.unknown` may name.
UNKNOWN_SETS = ("payload", "all")


@dataclass(frozen=True)
class IdentificationSettings:
    """How a run is identified (:func:`identify_run`).

    Attributes:
        unknown: ``"payload"``: the body that carries the ee (link and payload together) is
            unknown, every other body is the nominal one; ``"all"``: every parameter but the
            base's mass (which fixes the scale of the homogeneous equations ``Y pi = 0``) is
            unknown, and the identifiable combinations are estimated by the truncated step of
            :mod:`fsjf.identify.combinations` (the others, which leave no trace in the momentum
            nor in the joint torques, keep their nominal values).
        rate_hz: telemetry rate [Hz].
        angle_noise_rad, rate_noise_rad_s: noise standard deviations on the joint angles
            [rad] and on the joint and base rates [rad/s and m/s].
        seed: the noise's seed.
        cutoff_hz: the low-pass cutoff [Hz] of :func:`smoothed`; default (``None``): 1 Hz
            when there is noise, no filter without.
        base_mass_kg: for ``"all"``: the base's mass as told [kg] (default the nominal's).
    """

    unknown: str = "payload"
    rate_hz: float = 100.0
    angle_noise_rad: float = 0.0
    rate_noise_rad_s: float = 0.0
    seed: int = 0
    cutoff_hz: float | None = None
    base_mass_kg: float | None = None

    def __post_init__(self) -> None:
        if self.unknown not in UNKNOWN_SETS:
            raise InvalidArgumentError("unknown", self.unknown, " or ".join(UNKNOWN_SETS))
        check_positive("rate_hz", self.rate_hz, "a sample rate > 0 Hz")
        check_gain("angle_noise_rad", self.angle_noise_rad)
        check_gain("rate_noise_rad_s", self.rate_noise_rad_s)
        if self.cutoff_hz is not None:
            check_positive("cutoff_hz", self.cutoff_hz, "a cutoff > 0 Hz")
        if self.base_mass_kg is not None:
            check_positive("base_mass_kg", self.base_mass_kg, "a mass > 0 kg")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidArgumentError("seed", self.seed, "an integer >= 0")

    @property
    def noisy(self) -> bool:
        return bool(self.angle_noise_rad or self.rate_noise_rad_s)


@dataclass(frozen=True)
class RunIdentification:
    """What :func:`identify_run` found.

    Attributes:
        estimate: the :class:`~fsjf.identify.estimate.ParameterEstimate` (``"payload"``) or
            :class:`~fsjf.identify.combinations.CombinationEstimate` (``"all"``).
        identifiability: the :class:`~fsjf.identify.base_parameters.Identifiability` of the
            unknown columns on these samples (its ``dependent`` ones: not identifiable on their
            own, kept at their nominal values for ``"all"``).
        payload: the :class:`~fsjf.identify.estimate.PayloadEstimate` (``"payload"`` only).
        samples: the number of samples used (after :func:`smoothed`'s trim).
        settings: the settings.
    """

    estimate: object
    identifiability: object
    payload: object | None
    samples: int
    settings: IdentificationSettings


def identify_run(
    robot: Robot, run: SimulationResult, settings: IdentificationSettings = IdentificationSettings()
):
    """Identify a payload, or every identifiable combination, from an excitation run.

    Telemetry (:func:`momentum_samples`), the low-pass filter when noisy (:func:`smoothed`), the
    regressor (:func:`~fsjf.identify.regressor.stacked_regressor`), rows whitened
    (:func:`whitened`), then :func:`~fsjf.identify.estimate.estimate_parameters` (``"payload"``)
    or :func:`~fsjf.identify.combinations.estimate_combinations` (``"all"``).

    Args:
        robot: the NOMINAL model (a Robot).
        run: the plant's run from rest (momentum zero), sampled at least at ``settings.rate_hz``:
            t (N,) [s], q (N, nq), v (N, nv).
        settings: what is unknown, the telemetry's rate [Hz] and noise [rad, rad/s], the filter.

    Returns:
        A :class:`RunIdentification`.

    Raises:
        InvalidArgumentError: bad settings, or samples that do not identify the unknown
            parameters (the error names them).
    """
    from fsjf.identify.base_parameters import identifiable_parameters
    from fsjf.identify.combinations import estimate_combinations
    from fsjf.identify.covariance import correlation_lag
    from fsjf.identify.estimate import estimate_parameters, payload_from_estimate
    from fsjf.identify.regressor import body_columns, parameter_vector, payload_body

    t, q, v = momentum_samples(
        run,
        rate_hz=settings.rate_hz,
        angle_noise_rad=settings.angle_noise_rad,
        rate_noise_rad_s=settings.rate_noise_rad_s,
        seed=settings.seed,
    )
    cutoff = settings.cutoff_hz if settings.cutoff_hz is not None else (1.0 if settings.noisy else None)
    if cutoff is not None:
        t, q, v = smoothed(t, q, v, cutoff_hz=cutoff)
    y = whitened(robot, q, stacked_regressor(robot, q, v))
    known = parameter_vector(robot)
    if settings.unknown == "payload":
        columns = body_columns(robot, payload_body(robot))
    else:
        columns = np.arange(1, known.size)
        if settings.base_mass_kg is not None:
            known[0] = settings.base_mass_kg
    ident = identifiable_parameters(robot, y, columns=columns)
    if settings.unknown == "payload":
        lag = None if cutoff is None else correlation_lag(settings.rate_hz, cutoff)
        estimate = estimate_parameters(robot, y, known, bodies=[payload_body(robot)], correlation_lag=lag)
        payload = payload_from_estimate(robot, estimate)
    else:
        estimate = estimate_combinations(robot, y, known, columns)
        payload = None
    return RunIdentification(estimate, ident, payload, int(t.size), settings)


__all__ = [
    "UNKNOWN_SETS",
    "ExcitationSettings",
    "IdentificationSettings",
    "RunIdentification",
    "design_excitation",
    "identify_run",
    "momentum_samples",
    "regressor_condition",
    "run_excitation",
    "smoothed",
    "telemetry_times",
    "whitened",
]
