# gymnasium-robotics PointMaze (v3) built from an InK layout (1 m cells).
name: pointmaze
layout: u            # u, four_rooms, medium, hard, or a layout file
resolution: 1
start: null          # [x, y] maze cell; null = the first free cell
goal: null           # null = the last free cell
subgoal_budget: 300
stall_steps: 60
scripted_gain: 3.0
scripted_damping: 1.0
