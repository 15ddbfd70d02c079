# D* Lite on the knowledge map (unknown = free), incremental across discoveries.
defaults:
  - /schema/planner/dstar@_here_
  - _self_
name: dstar
tie: URDL           # order in which equal-cost moves are preferred (up, right, down, left)
subgoals: cell       # cell: the next cell of the path; line_of_sight: the farthest path cell a straight move reaches through known-free cells, within the low level's reach; polyline: on to the farthest point of the path's next leg in sight
clearance: 0.1       # line_of_sight: cells kept between the straight move and every cell not known free
