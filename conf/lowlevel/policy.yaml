# The pretrained goal-conditioned low level: SAC (PPO for the ant), weights-only checkpoint in the repo.
name: policy
checkpoint: ${env.name}   # ink/lowlevel/checkpoints/<name>.pt, or a path
carrot: ${env.carrot}     # cells; null = the distance the policy was trained to reach
stochastic: ${env.stochastic}  # sample the policy's Gaussian (PPO checkpoints), seeded by the run's seed
radius: 0.25              # subgoal reached within this many knowledge cells of its centre
recenter: ${env.recenter}            # per env (conf/env/*.yaml): walk back to the cell centre after a bump
unstick_steps: ${env.unstick_steps}  # per env: random actions after a stall
stall_steps: ${env.stall_steps}      # per env
budget: ${env.subgoal_budget}
