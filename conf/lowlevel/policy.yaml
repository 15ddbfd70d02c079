# The pretrained goal-conditioned low level: SAC (PPO for the ant), weights-only checkpoint in the repo.
name: policy
checkpoint: ${env.name}   # ink/lowlevel/checkpoints/<name>.pt, or a path
radius: 0.25              # subgoal reached within this many knowledge cells of its centre
stall_steps: ${env.stall_steps}  # per env (conf/env/*.yaml)
budget: ${env.subgoal_budget}
