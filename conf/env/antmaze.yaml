# gymnasium-robotics AntMaze (v5) built from an InK layout (4 m cells).
name: antmaze
layout: u
resolution: 1
start: null
goal: null
subgoal_budget: 600  # 4 m cells: the ant needs ~100-200 steps per cell
stall_steps: 150
scripted_gain: 0.0   # no scripted ant
scripted_damping: 0.0
