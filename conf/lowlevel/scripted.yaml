# Straight line to the subgoal centre: point envs and fast tests only, never a silent fallback.
name: scripted
gain: 1.0
damping: 0.0
radius: 0.25
stall_steps: 30
budget: 200
