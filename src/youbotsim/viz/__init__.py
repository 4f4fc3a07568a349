"""Pictures of simulations: headless stills (:mod:`~youbotsim.viz.render`) and videos
(:mod:`~youbotsim.viz.video`)."""
