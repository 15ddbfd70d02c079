# Straight line to the subgoal centre: point envs and fast tests only, never a silent fallback.
name: scripted
gain: ${env.scripted_gain}
damping: ${env.scripted_damping}
radius: 0.25
recenter: ${env.recenter}
unstick_steps: ${env.unstick_steps}
stall_steps: ${env.stall_steps}  # per env (conf/env/*.yaml)
budget: ${env.subgoal_budget}
