"""Records of the isolated handoff scenario (:func:`youbotsim.skills.scenario.run_handoff`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

from youbotsim.errors import ConfigError

if TYPE_CHECKING:
    from youbotsim.experiments.specs import TrialSpec

#: schema of a record of one handoff scenario trial
HANDOFF_SCHEMA = "youbotsim.handoff/1"


def handoff_parameters(overrides: Sequence[tuple[str, str]]) -> tuple[Any, Any, Any]:
    """``(giver's skill params, world config, receiver's skill params)`` of an isolated
    handoff from ``--set`` pairs: the giver is a delivery robot, the receiver an assembly
    robot, so ``delivery.X`` / ``assembly.X`` (e.g. the calibration's) apply to each. The
    scenario has no agents: ``agent.X`` pairs (the calibration's ``agent.delivery``, which
    chose whose calibration applies) do not enter it.

    Raises:
        ConfigError: an unknown name or a bad value (the message names the key).
    """
    from youbotsim.skills.params import apply_overrides
    from youbotsim.trial.config import as_given, role_name
    from youbotsim.trial.runner import ROLE_PREFIXES, TrialConfig, role_params

    # giver.X / receiver.X are the handoff's names of delivery.X / assembly.X
    given = [k for k, _v in overrides]
    overrides = tuple((role_name(k), v) for k, v in overrides if not k.startswith("agent."))
    plain = {k: v for k, v in overrides if not k.startswith(ROLE_PREFIXES)}
    try:
        params, world_config = apply_overrides(plain)
        roles = role_params(TrialConfig("handoff", overrides=overrides), params)
    except ConfigError as exc:
        raise as_given(exc, given) from None
    return roles.get("delivery", params), world_config, roles.get("assembly", params)


def refuse_agent_keys(keys: Sequence[str], flag: str = "--set") -> None:
    """A user's ``agent.X`` for a handoff: refused, since the scenario has no agents (the
    calibration's ``agent.X`` pairs are left out of it silently, as :func:`handoff_parameters`
    does; a user's would be dropped without a word).

    Raises:
        ConfigError: the first ``agent.X`` among ``keys``, naming ``flag``.
    """
    for k in keys:
        if k.startswith("agent."):
            raise ConfigError(flag, k, "does not apply to a handoff: the scenario has no agents (agent.X "
                                       "sets a team trial's scheduler); set skill and world parameters")


def run_handoff_spec(spec: TrialSpec) -> dict[str, Any]:
    """One handoff scenario trial (:func:`~youbotsim.skills.scenario.run_handoff`) as a record."""
    from youbotsim.skills.scenario import run_handoff

    params, world_config, receiver = handoff_parameters(spec.overrides)
    res = run_handoff(spec.seed, params, world_config, receiver_params=receiver)
    return {
        "schema": HANDOFF_SCHEMA,
        "seed": spec.seed,
        "success": bool(res.success),
        "failure": res.reason,
        "runtime_s": res.sim_time,
        "handoff_duration_s": res.handoff_duration,
        "pose_error_m": res.pose_error,
        "yaw_error_rad": res.yaw_error,
        "offers": res.offers,
        "attempts": res.attempts,
        "retargets": res.retargets,
        "giver_reason": res.giver_reason,
        "receiver_reason": res.receiver_reason,
        "handoffs": {"attempts": 1, "successes": int(bool(res.success)), "list": []},
        "wall": {"wall_time_s": res.wall_time},
    }


__all__ = ["HANDOFF_SCHEMA", "handoff_parameters", "run_handoff_spec"]
