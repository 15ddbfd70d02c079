# The pretrained goal-conditioned low level: SAC (PPO for the ant), weights-only checkpoint in the repo.
defaults:
  - /schema/lowlevel/policy@_here_
  - _self_
name: policy
checkpoint: null          # null: the env's shipped one (ink/lowlevel/checkpoints/<env>.pt); or a name or a path
radius: 0.25              # subgoal reached within this many knowledge cells of its centre
carrot: null              # targets shown at most this many cells away; null = the distance the policy was trained to reach
stochastic: false         # sample a PPO policy's Gaussian (seeded by the run) instead of acting with its mean
threads: 1                # torch threads for the policy's inference: 1 keeps parallel runs (sweeps, benches' jobs) from oversubscribing the cores; a lone run is no faster with more (README "Installing, the lock and CI")
