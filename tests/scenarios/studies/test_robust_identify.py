"""robust --identify: each controller also runs on the model identified from an excitation of
its trial's plant; on the nominal plant the identified model is the plant's, the task starts
where the excitation ended, the results do not depend on the job count."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from fsjf.errors import InvalidArgumentError, ScenarioError
from fsjf.identify.regressor import parameter_vector
from fsjf.robot.perturbation import PlantUncertainty
from fsjf.scenarios.spec import load_scenario
from fsjf.scenarios.studies.identification import ExcitationSettings
from fsjf.scenarios.studies.robust import RobustStudy, build_controller, closed_loop, run_study
from fsjf.scenarios.studies.robust_identify import base_kind, identified_trial_physics
from fsjf.scenarios.studies.robust_report import study_report
from fsjf.sim.disturbance import DisturbanceBounds

LIGHT_BASE = {"base_mass_kg": 100.0, "base_inertia_kg_m2": np.diag([100.0] * 3)}
#: A short excitation and task, so a trial takes seconds.
SHORT = ExcitationSettings(duration_s=6.0, candidates=1)


@pytest.fixture(scope="module")
def short_pd():
    return dataclasses.replace(load_scenario("pd-regulate"), duration_s=4.0)


def _study(scenario, uncertainty=None, **kwargs):
    uncertainty = PlantUncertainty() if uncertainty is None else uncertainty
    return RobustStudy(
        scenario, uncertainty, DisturbanceBounds(), trials=1, controllers=("pd",), base=LIGHT_BASE,
        identify=True, excitation=SHORT, **kwargs,
    )  # fmt: skip


def test_kinds_pair_every_controller_with_its_identified_twin(short_pd):
    study = dataclasses.replace(_study(short_pd), controllers=("pd", "smc"))
    assert study.kinds == ("pd", "smc", "pd+id", "smc+id")
    assert base_kind("smc+id") == "smc" and base_kind("pd") == "pd"
    assert dataclasses.replace(study, identify=False).kinds == ("pd", "smc")


def test_identify_is_refused_for_a_task_scenario_and_a_negative_noise(short_pd):
    with pytest.raises(ScenarioError, match="identify"):
        dataclasses.replace(_study(short_pd), scenario=load_scenario("track-ee"), controllers=("task-pd",))
    with pytest.raises(InvalidArgumentError, match="identify_noise_rad"):
        _study(short_pd, identify_noise_rad=-1e-4)


@pytest.fixture(scope="module")
def payload_trial(short_pd):
    """A plant with a 20 kg payload, identified noise-free, then the pd task from where the
    excitation ended."""
    study = _study(short_pd, PlantUncertainty(payload_kg=20.0))
    from fsjf.scenarios.studies.robust_identify import design_study_excitation

    excitation, _ = design_study_excitation(study, SHORT)
    captured = {}

    def build(kind, model, partition, scenario, design):
        captured["model"] = model
        return build_controller(kind, model, partition, scenario, design)

    def loop(plant, partition, q0, scenario, controller, disturbance=None, *, v0=None):
        captured.update(q0=q0, v0=v0, plant=plant)
        return closed_loop(plant, partition, q0, scenario, controller, disturbance, v0=v0)

    physics, plant, partition, extra = identified_trial_physics(
        study, "pd+id", 0, None, excitation, closed_loop=loop, build=build
    )
    return study, physics, plant, extra, captured


def test_the_identified_model_has_the_plants_mass_matrix(payload_trial):
    """The identifiable combinations fix M(q): the identified model's joint-space M^-1 is the
    plant's (the nominal model's, without the payload, is off by a factor of ~40 on the wrist)."""
    study, physics, plant, extra, captured = payload_trial
    model = captured["model"].model
    nominal = study.nominal()[0].model

    def joint_inverse(m, q):
        full = pin.crba(m, m.createData(), q)
        full = np.triu(full) + np.triu(full, 1).T
        return np.linalg.inv(full)[6:, 6:]

    for q in physics.q[:: max(1, len(physics.q) // 4)]:
        truth = joint_inverse(plant.model, q)
        assert np.linalg.norm(joint_inverse(model, q) - truth) <= 0.05 * np.linalg.norm(truth)
        assert np.linalg.norm(joint_inverse(nominal, q) - truth) >= 1.0 * np.linalg.norm(truth)
    assert extra["identification"]["residual_norm"] < 1e-3 * extra["identification"]["prior_residual_norm"]
    assert parameter_vector(captured["model"])[0] == plant.model.inertias[1].mass  # the told scale


def test_the_task_starts_where_the_excitation_ended(payload_trial):
    study, physics, plant, extra, captured = payload_trial
    assert np.array_equal(physics.q[0], captured["q0"]) and np.array_equal(physics.v[0], captured["v0"])
    assert extra["excitation"]["completed"] and extra["excitation"]["duration_s"] == SHORT.duration_s
    assert extra["excitation"]["base_turn_deg"] > 0.0 and extra["excitation"]["passive_excursion_deg"] > 0.0
    # the base's turn, by a second route: the excitation starts from the scenario's base
    # attitude (identity), so its end quaternion (x y z w) turns it by 2 atan2(|xyz|, |w|)
    assert study.scenario.base_pose[3:] == (0.0, 0.0, 0.0)
    quat = captured["q0"][3:7]
    turn_deg = np.degrees(2.0 * np.arctan2(np.linalg.norm(quat[:3]), abs(quat[3])))
    assert extra["excitation"]["base_turn_deg"] == pytest.approx(turn_deg, rel=1e-9)
    # momentum is still zero when the task starts (no disturbance): the excitation kept it
    h = pin.computeCentroidalMomentum(plant.model, plant.data, captured["q0"], captured["v0"]).vector
    assert np.abs(h).max() < 1e-5


@pytest.mark.slow  # two whole studies with excitations (~1 min on 2 cores); make test-slow runs it
def test_identified_trials_do_not_depend_on_the_job_count(short_pd):
    study = dataclasses.replace(
        _study(short_pd, PlantUncertainty.relative(0.2, payload_kg=20.0), identify_noise_rad=1e-5), trials=2
    )
    one, two = run_study(study, jobs=1), run_study(study, jobs=2)

    def stable(trials):  # everything but the wall times
        out = [{k: v for k, v in t.items() if k != "wall_s"} for t in trials]
        for t in out:
            if "identification" in t:
                t["identification"] = {
                    k: v for k, v in t["identification"].items() if not k.endswith("wall_s")
                }
        return out

    assert stable(one["trials"]) == stable(two["trials"])
    assert [t["controller"] for t in one["trials"]] == ["pd", "pd", "pd+id", "pd+id"]
    report = study_report(study, one)
    assert set(report["controllers"]) == {"pd", "pd+id"} and report["identify"] is True
    assert report["controllers"]["pd+id"]["excitation"]["duration_s"]["median"] == SHORT.duration_s
    # an identified model that is not positive definite gets no controller: its task is not run
    identified = [t for t in one["trials"] if t["controller"] == "pd+id"]
    unusable = [t for t in identified if not t["identification"]["positive_definite"]]
    assert all(not t["completed"] and not t["task_met"] and t["nfev"] == 0 for t in unusable)
    assert all(t["nfev"] > 0 for t in identified if t not in unusable)
    assert report["controllers"]["pd+id"]["not_positive_definite"] == len(unusable)
