"""Run one assembly trial to its end: :func:`run_trial`, a thin wrapper over
:class:`~youbotsim.trial.loop.Trial` that returns the record as a dict.

The trial's pieces live in their own modules and are importable from here as before:
:mod:`~youbotsim.trial.config` (``TrialConfig``, parameter resolution),
:mod:`~youbotsim.trial.schedule` (supply changes, failures), :mod:`~youbotsim.trial.deploy`
(the reachability check and the site plan: cache, start poses, homes), :mod:`~youbotsim.trial.loop` (the stepped trial) and
:mod:`~youbotsim.trial.record_builder`. A trial with a video is made by
:func:`youbotsim.make` (``video=PATH``): the video recorder lives in :mod:`youbotsim.viz`,
above this layer.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

from youbotsim.errors import ConfigError
from youbotsim.scheduling.supply import SupplyEvent, SupplyTrigger, parse_supply
from youbotsim.trial.config import (
    ROLE_PREFIXES,
    TRIAL_SET_KEYS,
    TrialConfig,
    param_text,
    resolve_parameters,
    role_params,
)
from youbotsim.trial.deploy import check_deployable, deploy, scene_config
from youbotsim.trial.loop import Trial
from youbotsim.trial.schedule import Failure, parse_failure

__all__ = [
    "Failure", "ROLE_PREFIXES", "SupplyEvent", "SupplyTrigger", "TRIAL_SET_KEYS", "Trial", "TrialConfig",
    "check_deployable", "deploy", "param_text", "parse_failure", "parse_supply", "resolve_parameters",
    "role_params", "run_trial", "scene_config",
]


def run_trial(
    config: TrialConfig,
    out_dir: str | Path | None = None,
    *,
    video: bool = False,
    on_step: Callable[[Any], None] | None = None,
) -> dict[str, Any]:
    """Run one trial and return its record dict (written to ``out_dir/record.json`` if given).

    Args:
        config: the trial.
        out_dir: where to write ``record.json``.
        video: must be False here; ``youbotsim.make(..., video=PATH)`` records a video.
        on_step: called with the :class:`~youbotsim.executor.team.TeamExecutor` after every
            control period until the structure is complete or the trial fails.

    Raises:
        ConfigError, BlueprintError: bad configuration (before anything runs).
    """
    if video:
        raise ConfigError("run_trial", "video", "use youbotsim.make(..., video=PATH) for a trial with a video")
    record = Trial(config, on_step=on_step).run()
    if out_dir is not None:
        record.write(Path(out_dir) / "record.json")
    return record.to_dict()
