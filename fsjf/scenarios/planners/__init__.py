"""How a ``kind = "plan"`` scenario is carried out, one module per planner family.

- :mod:`~fsjf.scenarios.planners.task_reference`: what the scenario asks for, as functions
  of time (passive reference, ee trajectory, eq 42's task velocity), used by every planner;
- :mod:`~fsjf.scenarios.planners.planner_choice`: which planner ``auto`` runs, and why;
- :mod:`~fsjf.scenarios.planners.first_order_task`: ``exact`` / ``paper`` first-order plans
  and their physics replay (or the eq 82 PD fallback);
- :mod:`~fsjf.scenarios.planners.ocp_task`: ``ocp``, the optimal-control plan executed with
  feedback;
- :mod:`~fsjf.scenarios.planners.task_pd_task`: ``task-pd`` and ``ocp+task-pd``.

:func:`fsjf.scenarios.runner.run_scenario` dispatches to them.
"""
