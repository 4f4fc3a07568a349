"""The team without physics: the discrete-event simulator of the paper's Section IV
(:mod:`~youbotsim.sim.abstract`)."""
