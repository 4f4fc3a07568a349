"""Progress of one long physics run on stderr: a tqdm bar of the simulated time (and of the
parts placed, for a trial), shown only when stderr is a terminal, so piped output and the
tests see nothing. Reading the clock and the placements changes nothing in the simulation.
"""

from __future__ import annotations

from typing import Any, Callable

#: the bar is redrawn every this many control periods, at most once every REDRAW_S [s] of wall time
REFRESH_STEPS = 25
REDRAW_S = 0.2


class SimProgress:
    """A bar over simulated time [s] up to ``limit``; ``parts`` adds a placed-parts count.

    Args:
        desc: the bar's label (e.g. ``"run square"``).
        limit: the run's simulated time limit [s].
        parts: the parts to place, or ``None`` (no count shown).
    """

    def __init__(self, desc: str, limit: float, parts: int | None = None) -> None:
        from tqdm import tqdm

        from youbotsim.outputs import bar_width

        self._bar = tqdm(total=round(float(limit)), desc=desc, unit="s", leave=False, disable=None, **bar_width(),
                         bar_format="{desc}: {percentage:3.0f}%|{bar}| "
                         "{n:.0f}/{total:.0f} s simulated [{elapsed}<{remaining}]{postfix}")
        self._parts = parts
        self._steps = 0
        self._drawn = 0.0  # wall time of the last redraw [s]

    def update(self, t: float, placed: int | None = None) -> None:
        """Record simulated time ``t`` [s] and ``placed`` parts (redrawn every few calls)."""
        self._steps += 1
        if self._steps % REFRESH_STEPS:
            return
        import time

        now = time.monotonic()
        if now - self._drawn < REDRAW_S:
            return
        self._drawn = now
        self._bar.n = min(float(t), float(self._bar.total))
        if self._parts is not None and placed is not None:
            self._bar.set_postfix_str(f"{placed}/{self._parts} parts placed", refresh=False)
        self._bar.refresh()

    def close(self) -> None:
        """Remove the bar."""
        self._bar.close()


def world_ticker(progress: SimProgress, then: Callable[[Any], None] | None = None) -> Callable[[Any], None]:
    """An ``on_tick(world)`` callback that updates ``progress`` and then calls ``then``."""

    def tick(world: Any) -> None:
        progress.update(world.t)
        if then is not None:
            then(world)

    return tick


def run_with_progress(trial: Any, desc: str) -> Any:
    """:meth:`youbotsim.trial.loop.Trial.run` with a bar of its simulated time and parts placed;
    returns the record."""
    progress = SimProgress(desc, trial.config.max_time, len(trial.blueprint))
    try:
        while not trial.done:
            trial.step()
            progress.update(trial.world.t, len(trial.executor.placements))
    finally:
        progress.close()
    return trial.record
