# Optimal policy over a small prior belief set (exact AND-OR search; fails clearly past node_budget).
defaults:
  - /schema/planner/exact@_here_
  - _self_
name: exact
belief: h
node_budget: 2000000
