# A* replanning from scratch at every step on the knowledge map (unknown = free).
name: astar
tie: URDL
