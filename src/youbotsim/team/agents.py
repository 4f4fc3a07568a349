"""The agents and their protocol in one namespace (the executors import it as ``A``).

The code lives in :mod:`~youbotsim.team.protocol` (messages, activities, outcomes, commands),
:mod:`~youbotsim.team.agent` (team, config, base agent), :mod:`~youbotsim.team.assembly`,
:mod:`~youbotsim.team.delivery` and :mod:`~youbotsim.team.factory`.
"""

from __future__ import annotations

from youbotsim.team import protocol as _protocol
from youbotsim.team.agent import DELIVERY_MODES, Agent, AgentConfig, Team
from youbotsim.team.assembly import AssemblyAgent
from youbotsim.team.delivery import DeliveryAgent
from youbotsim.team.factory import make_agents
from youbotsim.team.protocol import *  # noqa: F401,F403 - the protocol's names, re-exported

__all__ = sorted(
    list(_protocol.__all__)
    + ["Agent", "AgentConfig", "AssemblyAgent", "DELIVERY_MODES", "DeliveryAgent", "Team", "make_agents"]
)
