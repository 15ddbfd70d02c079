# gymnasium-robotics AntMaze (v5) built from an InK layout (4 m cells).
name: antmaze
layout: u
resolution: 1
start: [0, 0]        # the U traversed end to end (the benchmark pair); null = the first free cell
goal: [0, 2]         # null = the last free cell
subgoal_budget: 600  # 4 m cells: the ant needs ~100-200 steps per cell
carrot: 0.6    # the ant walks on, chasing a target 0.6 cells ahead (null = its trained reach, 1 cell)
stochastic: true   # act as trained: the deterministic mean can freeze the ant in a still pose
recenter: 0.35     # after a bump the ant walks back to its cell's centre before turning
unstick_steps: 20  # after a stall, 20 random actions shake the ant out of a still pose
stall_steps: 150
scripted_gain: 0.0   # no scripted ant
scripted_damping: 0.0
