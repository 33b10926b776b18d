"""Studies that run many scenarios on the executors of :mod:`fsjf.analysis.executors`.

- :mod:`~fsjf.scenarios.studies.atlas` and :mod:`~fsjf.scenarios.studies.atlas_report`:
  ``fsjf atlas``, every scenario for every failure set; :mod:`~fsjf.scenarios.studies.atlas_cache`:
  its content-addressed cache of finished cells (reuse, resume after an interruption);
- :mod:`~fsjf.scenarios.studies.robust`, :mod:`~fsjf.scenarios.studies.robust_task` and
  :mod:`~fsjf.scenarios.studies.robust_report`: ``fsjf robust``, Monte Carlo trials of
  controllers designed on the nominal model and run on perturbed plants.
"""
