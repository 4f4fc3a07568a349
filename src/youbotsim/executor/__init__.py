"""The physics executor: the team's agents driving skills on the simulated robots.

- :mod:`~youbotsim.executor.executor`: :class:`~youbotsim.executor.executor.TeamExecutor`, which
  runs every agent's activities as skills, one control period at a time;
- :mod:`~youbotsim.executor.actions`: the skill compositions for each activity and their
  recoveries;
- :mod:`~youbotsim.executor.layout`: where the team works (homes, handoff cells, waiting poses);
- :mod:`~youbotsim.executor.cache`: the part cache's bookkeeping (the executor plays the cache);
- :mod:`~youbotsim.executor.records`: activity, handoff and placement records for the metrics.

The submodules are imported on demand (the executor pulls in MuJoCo); ``youbotsim.executor.team``
keeps the names at their old address.
"""
