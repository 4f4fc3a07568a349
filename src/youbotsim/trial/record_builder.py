"""The record of a finished trial, built from the executor, the world and the schedules
(the keys are documented in :mod:`youbotsim.trial.record`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import mujoco

from youbotsim.blueprint import Blueprint
from youbotsim.trial.config import TRIAL_SET_KEYS, TrialConfig
from youbotsim.trial.record import SCHEMA


@dataclass(frozen=True)
class TrialParameters:
    """The resolved settings of a trial (what the record's ``parameters`` lists).

    Attributes:
        config: the trial config with its ``trial.X`` overrides applied.
        skills: the trial-wide :class:`~youbotsim.skills.params.SkillParams`.
        world: the :class:`~youbotsim.physics.world.WorldConfig`.
        agent: the :class:`~youbotsim.team.agents.AgentConfig`.
    """

    config: TrialConfig
    skills: Any
    world: Any
    agent: Any


def doing(ex: Any) -> str:
    """What each robot is doing, for failure messages (``youbot0: place/lower, ...``)."""
    out = []
    for name in ex.team.names:
        if name in ex.dead:
            out.append(f"{name}: dead")
            continue
        run = ex.running.get(name)
        if run is None:
            out.append(f"{name}: idle")
        else:
            phase = run.skill.phase if run.skill is not None else ""
            out.append(f"{name}: {run.record.kind}" + (f"/{phase}" if phase else ""))
    gave_up = getattr(ex, "gave_up", {})
    if gave_up:  # parts whose every placement candidate failed, and why
        out.append("gave up: " + "; ".join(f"part {p}: {why}" for p, why in sorted(gave_up.items())))
    return ", ".join(out)


def judge_parts(ex: Any, blueprint: Blueprint, config: TrialConfig,
                physics_ok: bool) -> tuple[list[dict[str, Any]], bool]:
    """Per part: its placement and its final pose error (ground truth); whether all stand.

    Args:
        physics_ok: the physics is still valid (after a blow-up no pose is judged).
    """
    parts = []
    all_ok = True
    for part in blueprint:
        pl = ex.placements.get(part.id)
        entry: dict[str, Any] = {"id": part.id, "type": part.type, "placed_at": None, "placed_by": None,
                                 "body": None, "error_at_place_m": None, "position_error_m": None,
                                 "angle_error_rad": None, "standing": False}
        if pl is not None:
            entry.update(placed_at=pl.t, placed_by=pl.robot, body=pl.body, error_at_place_m=pl.error_at_place[0])
            if physics_ok and pl.body:
                dp, da = ex.world.placement_error(pl.body, part.pose)
                entry.update(position_error_m=dp, angle_error_rad=da,
                             standing=bool(dp <= config.position_tolerance and da <= config.angle_tolerance))
        all_ok = all_ok and entry["standing"]
        parts.append(entry)
    return parts, all_ok


def _robots(ex: Any, runtime: float, failed_at: dict[str, float]) -> list[dict[str, Any]]:
    robots = []
    for name in ex.team.names:
        agent = ex.agents[name]
        end = min(runtime, failed_at.get(name, runtime))
        busy = ex.busy_time(name, end)
        robots.append({
            "name": name,
            "role": agent.role,
            "utilization": busy / runtime if runtime > 0 else 0.0,
            "busy_s": busy,
            "failed_at": failed_at.get(name),
            "deliveries": getattr(agent, "deliveries", None),
            "placed": list(getattr(agent, "placed_by_me", [])),
        })
    return robots


def _activity_log(ex: Any) -> dict[str, list[dict[str, Any]]]:
    return {
        name: [
            {"t0": r.t0, "t1": r.t1, "kind": r.kind, "detail": r.detail, "ok": r.ok, "reason": r.reason,
             "wait_s": r.wait, "phases": [list(p) for p in r.phases]}
            for r in ex.activity_log[name]
        ]
        for name in ex.team.names
    }


def _parameters(p: TrialParameters, ex: Any, world: Any) -> dict[str, Any]:
    from youbotsim.scheduling.ordering import priority_source

    config = p.config
    source = priority_source(p.agent.priority)  # a policy of one's own from a file: its digest
    return {**({"priority_sha256": source} if source is not None else {}),
        "skills": dataclasses.asdict(p.skills),
        # per role, where ``assembly.X`` / ``delivery.X`` overrides give it its own
        "role_skills": {r: dataclasses.asdict(rp) for r, rp in sorted(ex.role_params.items())},
        "localization": dataclasses.asdict(p.world.localization),
        "network": dataclasses.asdict(p.world.network),
        "control_period": world.control_period,
        "timestep": float(world.model.opt.timestep),
        "agent": dataclasses.asdict(p.agent),
        "trial": {k: getattr(config, k) for k in TRIAL_SET_KEYS},
        "overrides": {k: v for k, v in config.overrides},
        "supply": [ev.describe() for ev in config.supply],
        "fail": [[f.robot, f.time] for f in config.failures],
    }


def build_record(p: TrialParameters, blueprint: Blueprint, blueprint_file: str, ex: Any, *,
                 blueprint_sha256: str | None = None, runtime: float, success: bool, failure: str | None, parts: list[dict[str, Any]],
                 standing: bool, supply_log: list[dict[str, Any]], failed_at: dict[str, float],
                 wall: dict[str, Any]) -> dict[str, Any]:
    """The record dict of a finished trial.

    Args:
        p: the trial's resolved settings.
        blueprint: the structure; ``blueprint_file``: where it was read from;
            ``blueprint_sha256``: its :meth:`~youbotsim.blueprint.Blueprint.digest`.
        ex: the :class:`~youbotsim.executor.team.TeamExecutor` after the trial.
        runtime: simulated time of the trial [s] (the last placement when it completed).
        success, failure, parts, standing: the outcome (:func:`judge_parts`).
        supply_log: the supply changes as applied; ``failed_at``: robot -> stop time [s].
        wall: the wall-clock figures.
    """
    config, world = p.config, ex.world
    judged = [h for h in ex.handoffs if h.success is not None]
    st = world.network.stats
    return {
        "schema": SCHEMA,
        "blueprint": {"name": blueprint.name, "file": blueprint_file, "parts": len(blueprint),
                      "sha256": blueprint_sha256},
        "seed": config.seed,
        "team": {"assembly": config.n_assembly, "delivery": config.n_delivery,
                 "assembly_robots": list(ex.team.assembly), "delivery_robots": list(ex.team.delivery)},
        "parameters": _parameters(p, ex, world),
        "runtime_s": runtime,
        "success": bool(success),
        "failure": failure,
        "robots": _robots(ex, runtime, failed_at),
        "activity_log": _activity_log(ex),
        "handoffs": {"attempts": len(judged), "successes": sum(1 for h in judged if h.success),
                     "list": [dataclasses.asdict(h) for h in ex.handoffs]},
        "parts": parts,
        "placement_attempts": ex.placement_attempts,
        "structure_standing": bool(standing),
        "supply_log": supply_log,
        "failures": [{"robot": n, "t": t} for n, t in sorted(failed_at.items(), key=lambda kv: (kv[1], kv[0]))],
        "collisions": [list(c) for c in world.robot_collisions],
        "messages": {"sent": st.sent, "delivered": st.delivered, "lost": st.lost, "dropped_down": st.dropped_down},
        "wall": wall,
        "provenance": {"mujoco": mujoco.__version__},  # another MuJoCo version can move the numbers
    }
