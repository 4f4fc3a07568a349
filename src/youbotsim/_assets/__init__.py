"""Data shipped inside the wheel: ``models/`` and ``blueprints/`` of the repository (see youbotsim.assets)."""
