# The noisy point environment (SoRB-style) on a shipped layout or a layout file.
name: pointenv
layout: four_rooms   # u, four_rooms, medium, hard, or a path to a layout file
resize: 2            # world units per maze cell
noise: 0.1           # std of the Gaussian action noise
resolution: 1        # knowledge-map cells per maze cell
start: null          # [x, y] maze cell; null = the first free cell (bottom-left)
goal: null           # null = the last free cell (top-right)
subgoal_budget: 200  # low-level steps per subgoal before the monitor reports a timeout
carrot: null   # targets shown to a learned policy at most this many cells away; null = its trained reach
stochastic: false  # sample a PPO policy's action noise instead of its mean
recenter: null     # cells off its cell's centre beyond which the agent first walks back to it
unstick_steps: 0   # random actions after a stall, to shake a still pose loose
stall_steps: 30      # steps without progress before it reports a stall
scripted_gain: 1.0   # lowlevel=scripted: action = gain (target - position) - damping velocity
scripted_damping: 0.0
