# The noisy point environment (SoRB-style) on a shipped layout or a layout file.
defaults:
  - /schema/env/pointenv@_here_
  - _self_
name: pointenv
layout: four_rooms   # u, four_rooms, medium, hard, or a path to a layout file
resize: 2            # world units per maze cell
noise: 0.1           # std of the Gaussian action noise
substeps: 10         # integration substeps of a step (walls are checked at each)
resolution: 1        # knowledge-map cells per maze cell
start: null          # [x, y] maze cell; null = the layout's standard pair (u, gr_medium, gr_large), else the first free cell (bottom-left)
goal: null           # null = the standard pair's goal, else the last free cell (top-right)
subgoals: polyline   # the path planners' default planner.subgoals here (issue #36: the farthest point of the path in sight, within the low level's reach)
executor:
  budget: 200        # low-level steps per subgoal before the monitor reports a timeout
  stall_steps: 30    # steps without progress before it reports a stall
  min_progress: 0.02 # cells: a step nearer the subgoal than the best by less is no progress
  handover: 0.45     # cells: a subgoal on the way counts as reached this near its point, inside its cell, and the next follows without a stop (0: at lowlevel.radius; the goal always at lowlevel.radius)
scripted:            # lowlevel=scripted: action = gain (target - position) - damping velocity
  gain: 1.0
  damping: 0.0
