"""Experiments: declarative configs -> seeded trial specs -> raw records -> tables and plots.

- :mod:`~youbotsim.experiments.config`: the YAML configs of ``experiments/``;
- :mod:`~youbotsim.experiments.specs`: one spec per trial, with its seed;
- :mod:`~youbotsim.experiments.pool`: running specs (worker processes or Ray, resuming);
- :mod:`~youbotsim.experiments.records`: the records on disk;
- :mod:`~youbotsim.experiments.handoff`: records of the isolated handoff scenario;
- :mod:`~youbotsim.experiments.provenance`, :mod:`~youbotsim.experiments.paths`: code version, paths;
- :mod:`~youbotsim.experiments.reports`, :mod:`~youbotsim.experiments.stats`: tables from records;
- :mod:`~youbotsim.experiments.figure2`: the paper's Fig. 2 on the abstract simulator;
- :mod:`~youbotsim.experiments.runner`: the config-to-records names in one namespace.
"""
