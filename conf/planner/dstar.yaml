# D* Lite on the knowledge map (unknown = free), incremental across discoveries.
defaults:
  - /schema/planner/dstar@_here_
  - _self_
name: dstar
tie: URDL           # order in which equal-cost moves are preferred (up, right, down, left)
