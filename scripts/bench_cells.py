"""One atlas-style cell set up for the CSQP benchmark scripts (``bench_hard_starts.py``,
``bench_csqp_line_search.py``): the scenario with one passive joint and its target, and the
task and hard constraints of ``fsjf run NAME --planner ocp``
(:func:`fsjf.scenarios.planners.ocp_hard.scenario_hard_constraints`), with the soft stage's
velocity weight (:data:`fsjf.motion.ocp_two_stage.WARM_VELOCITY_WEIGHT`)."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp_two_stage import WARM_VELOCITY_WEIGHT
from fsjf.scenarios.joint_inputs import initial_configuration, with_overrides
from fsjf.scenarios.planners.ocp_hard import scenario_hard_constraints
from fsjf.scenarios.planners.ocp_task import ocp_task_from_scenario
from fsjf.scenarios.runner import scenario_robot
from fsjf.scenarios.spec import load_scenario


def add_cell_arguments(parser, passive: int = 2, target_deg: float = 0.0, knots: int = 50) -> None:
    """``--scenario``, ``--passive``, ``--target-deg`` and ``--knots`` of :func:`constrained_cell`
    on an ``argparse`` parser, with these defaults (the scenario's: track-ee-and-regulate)."""
    parser.add_argument("--scenario", default="track-ee-and-regulate")
    parser.add_argument("--passive", type=int, default=passive)
    parser.add_argument("--target-deg", type=float, default=target_deg)
    parser.add_argument("--knots", type=int, default=knots)


def constrained_cell(scenario_name: str, passive: int, target_deg: float, knots: int) -> SimpleNamespace:
    """``scenario`` (with the failure set), ``robot``, ``partition``, ``q0`` (nq,), ``v0`` (nv,) zeros, ``task`` (its rate bound the
    constraints', its velocity weight at least WARM_VELOCITY_WEIGHT) and ``hard`` of
    ``scenario_name`` with joint ``passive`` passive, its target ``target_deg`` [deg], over
    ``knots`` knots."""
    base = load_scenario(scenario_name)
    robot = scenario_robot(base)
    scenario = with_overrides(base, robot, passive=(passive,), targets_deg=[target_deg])
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    task = ocp_task_from_scenario(robot, scenario, q0, {"knots": knots})
    hard = scenario_hard_constraints(robot, scenario, task)
    weights = dataclasses.replace(task.weights, velocity=max(task.weights.velocity, WARM_VELOCITY_WEIGHT))
    task = dataclasses.replace(task, velocity_bound_rad_s=hard.velocity_bound_rad_s, weights=weights)
    return SimpleNamespace(
        scenario=scenario,
        robot=robot,
        partition=partition,
        q0=q0,
        v0=np.zeros(robot.nv),
        task=task,
        hard=hard,
    )
