"""The InK loop: the agent (plan, execute, monitor, update the map), the monitor's events, how a
goal ends (``outcome``), SoRB's state-graph loop beside it, and the symbolic simulator that scores
a planner over a belief set (``evaluate``)."""
