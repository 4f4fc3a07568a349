"""One agent per robot of a team."""

from __future__ import annotations

from youbotsim.blueprint import Blueprint
from youbotsim.team.agent import Agent, AgentConfig, Team
from youbotsim.team.assembly import AssemblyAgent
from youbotsim.team.delivery import DeliveryAgent


def make_agents(blueprint: Blueprint, team: Team, config: AgentConfig | None = None) -> dict[str, Agent]:
    """One agent per robot of ``team``, assembly robots first."""
    agents: dict[str, Agent] = {}
    for a in team.assembly:
        agents[a] = AssemblyAgent(a, blueprint, team, config)
    for d in team.delivery:
        agents[d] = DeliveryAgent(d, blueprint, team, config)
    return agents


__all__ = ["make_agents"]
