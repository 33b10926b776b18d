"""Joint failures (and brakes) that happen during a task, and the recovery from them.

- :mod:`~fsjf.scenarios.events.event_spec`: the ``[[events]]`` / ``locked`` / ``[recovery]``
  tables and ``--event T:J:MODE``, validated;
- :mod:`~fsjf.scenarios.events.event_task`: an event run, judged with and without recovery;
- :mod:`~fsjf.scenarios.events.event_control`: the nominal controller across mode changes;
- :mod:`~fsjf.scenarios.events.event_recovery`: the optimal-control re-plan from the moving
  state;
- :mod:`~fsjf.scenarios.events.event_report`: the summary's event records.

The piecewise simulation itself is :mod:`fsjf.sim.events`.
"""
