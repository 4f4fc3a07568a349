"""One assembly trial on the physics.

- :mod:`~youbotsim.trial.config`: :class:`TrialConfig` and how parameter overrides resolve;
- :mod:`~youbotsim.trial.schedule`: supply changes and robot failures, parsed and fired;
- :mod:`~youbotsim.trial.deploy`: the reachability check and the site plan (where the cache and the robots start);
- :mod:`~youbotsim.trial.loop`: :class:`Trial`, stepped one control period at a time;
- :mod:`~youbotsim.trial.record_builder` and :mod:`~youbotsim.trial.record`: the record, its
  JSON file and the typed :class:`TrialRecord`;
- :mod:`~youbotsim.trial.runner`: :func:`run_trial`, a trial run to its end.

:func:`youbotsim.make` is the entry point for users.
"""
