# gymnasium-robotics PointMaze (v3) built from an InK layout (1 m cells).
name: pointmaze
layout: u            # u, four_rooms, medium, hard, or a layout file
resolution: 1
start: null          # [x, y] maze cell; null = the first free cell
goal: null           # null = the last free cell
subgoal_budget: 300
carrot: null   # targets shown to a learned policy at most this many cells away; null = its trained reach
stochastic: false  # sample a PPO policy's action noise instead of its mean
recenter: null     # cells off its cell's centre beyond which the agent first walks back to it
unstick_steps: 0   # random actions after a stall, to shake a still pose loose
stall_steps: 60
scripted_gain: 3.0
scripted_damping: 1.0
