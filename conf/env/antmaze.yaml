# @package _global_
# gymnasium-robotics AntMaze (v5) built from an InK layout (4 m cells). Selects lowlevel=ant (the
# shipped PPO ant and its recovery behaviour); `lowlevel=policy` runs the same policy without it.
defaults:
  - /schema/env/maze@env
  - _self_
  - override /lowlevel: ant
env:
  name: antmaze
  layout: u
  resolution: 1
  start: null          # [x, y] maze cell; null = the layout's standard pair (the U: (0, 0) -> (0, 2), end to end,
  goal: null           # the benchmark pair; gr_medium / gr_large: D4RL's far pair), else the first / last free cell
  subgoals: cell       # the path planners' default planner.subgoals here: the ant's trained reach is one cell, so no rule skips one
  executor:
    budget: 600        # 4 m cells: the ant needs ~100-200 steps per cell
    stall_steps: 150
    min_progress: 0.02 # cells: a step nearer the subgoal than the best by less is no progress (counts toward the stall)
