"""The decentralized team (Algorithm 1): one agent per robot, talking only by messages.

- :mod:`~youbotsim.team.protocol`: the messages, activities, outcomes and commands between
  agents and the executors that carry them out;
- :mod:`~youbotsim.team.agent`: :class:`~youbotsim.team.agent.Team`,
  :class:`~youbotsim.team.agent.AgentConfig` and the base agent (heartbeats, failure detection);
- :mod:`~youbotsim.team.assembly`, :mod:`~youbotsim.team.delivery`: the two roles;
- :mod:`~youbotsim.team.cache`: the part cache as a network endpoint and a robot's side of
  its dialog (both executors);
- :mod:`~youbotsim.team.factory`: ``make_agents``;
- :mod:`~youbotsim.team.agents`: all of the above in one namespace.
"""
