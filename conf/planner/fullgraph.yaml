# The non-InK protocol (RGL-style): explore until the abstract graph is complete, then plan on it.
defaults:
  - /schema/planner/fullgraph@_here_
  - _self_
name: fullgraph
tie: URDL             # order in which equal-cost moves are preferred
explore_budget: null  # decisions of exploration at most; null = until every reachable edge has been tried
