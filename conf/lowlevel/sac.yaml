# The pretrained goal-conditioned SAC low level (weights-only checkpoint shipped in the repo).
name: sac
checkpoint: ${env.name}   # ink/lowlevel/checkpoints/<name>.pt, or a path
radius: 0.25              # subgoal reached within this many knowledge cells of its centre
stall_steps: 30           # monitor: no progress for this many steps -> wall at the subgoal
budget: 200               # monitor: steps per subgoal before a timeout
