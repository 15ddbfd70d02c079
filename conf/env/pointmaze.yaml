# gymnasium-robotics PointMaze (v3) built from an InK layout (1 m cells).
defaults:
  - /schema/env/maze@_here_
  - _self_
name: pointmaze
layout: u            # u, four_rooms, medium, hard, or a layout file
resolution: 1
start: null          # [x, y] maze cell; null = the layout's standard pair (u, gr_medium, gr_large), else the first free cell
goal: null           # null = the standard pair's goal, else the last free cell
subgoals: polyline   # the path planners' default planner.subgoals here (issue #36: the farthest point of the path in sight, within the low level's reach)
executor:
  budget: 300
  stall_steps: 60
  min_progress: 0.02 # cells: a step nearer the subgoal than the best by less is no progress
  handover: 0.45     # cells: a subgoal on the way counts as reached this near its point, inside its cell, and the next follows without a stop (0: at lowlevel.radius; the goal always at lowlevel.radius)
scripted:            # a force-driven point: a straight line needs damping
  gain: 3.0
  damping: 1.0
