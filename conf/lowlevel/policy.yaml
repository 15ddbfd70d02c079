# The pretrained goal-conditioned low level: SAC (PPO for the ant), weights-only checkpoint in the repo.
name: policy
checkpoint: ${env.name}   # ink/lowlevel/checkpoints/<name>.pt, or a path
radius: 0.25              # subgoal reached within this many knowledge cells of its centre
stall_steps: 30           # monitor: no progress for this many steps -> wall at the subgoal
budget: 200               # monitor: steps per subgoal before a timeout
