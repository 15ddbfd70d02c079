# D* Lite on the knowledge map (unknown = free), incremental across discoveries.
defaults:
  - /schema/planner/dstar@_here_
  - _self_
name: dstar
tie: URDL           # order in which equal-cost moves are preferred (up, right, down, left)
subgoals: ${oc.select:env.subgoals,cell}   # the env's default (env.subgoals: polyline on pointenv / pointmaze, else cell); cell: the next cell of the path; line_of_sight: the farthest path cell a straight move reaches through known-free cells, within the low level's reach; polyline: on to the farthest point of the path's next leg in sight; shortest: the same over every shortest path; geodesic: once the map knows the way, the point in sight whose move plus the Chebyshev geodesic on is least (the floor's metric)
clearance: 0.1       # line_of_sight: cells kept between the straight move and every cell not known free
