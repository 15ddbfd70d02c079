# A* replanning from scratch at every step on the knowledge map (unknown = free).
defaults:
  - /schema/planner/astar@_here_
  - _self_
name: astar
tie: URDL           # order in which equal-cost moves are preferred (up, right, down, left)
