"""The agents and their protocol in one namespace (the executors import it as ``A``).

The code lives in :mod:`~youbotsim.team.protocol` (messages, activities, outcomes, commands),
:mod:`~youbotsim.team.agent` (team, config, base agent), :mod:`~youbotsim.team.assembly`,
:mod:`~youbotsim.team.delivery` and :mod:`~youbotsim.team.factory`.
"""

from __future__ import annotations

from youbotsim.team.agent import DELIVERY_MODES, Agent, AgentConfig, Team
from youbotsim.team.assembly import AssemblyAgent
from youbotsim.team.delivery import DeliveryAgent
from youbotsim.team.factory import make_agents
from youbotsim.team.protocol import (
    AGENT_MESSAGES,
    Abort,
    Activity,
    Arrived,
    Command,
    Demand,
    Fetch,
    Handoff,
    HandoffAbort,
    HandoffEnd,
    HandoffStart,
    Heartbeat,
    Message,
    Outcome,
    PartPlaced,
    Place,
    Result,
    Return,
    Send,
    SlotCancel,
    SlotReply,
    SlotRequest,
    Start,
    SupplyChange,
    SupplyStatus,
    TRAVEL_PURPOSES,
    Travel,
)

__all__ = [
    "AGENT_MESSAGES",
    "Abort",
    "Activity",
    "Agent",
    "AgentConfig",
    "Arrived",
    "AssemblyAgent",
    "Command",
    "DELIVERY_MODES",
    "DeliveryAgent",
    "Demand",
    "Fetch",
    "Handoff",
    "HandoffAbort",
    "HandoffEnd",
    "HandoffStart",
    "Heartbeat",
    "Message",
    "Outcome",
    "PartPlaced",
    "Place",
    "Result",
    "Return",
    "Send",
    "SlotCancel",
    "SlotReply",
    "SlotRequest",
    "Start",
    "SupplyChange",
    "SupplyStatus",
    "TRAVEL_PURPOSES",
    "Team",
    "Travel",
    "make_agents",
]
