# Straight line to the subgoal centre: point envs and fast tests only, never a silent fallback.
defaults:
  - /schema/lowlevel/scripted@_here_
  - _self_
name: scripted
radius: 0.25
reach: 3.0           # maze cells: the farthest subgoal planner.subgoals=line_of_sight sends it
gain: null           # null: the env's (env.scripted.gain)
damping: null        # null: the env's (env.scripted.damping)
