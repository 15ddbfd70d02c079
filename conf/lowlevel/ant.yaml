# The shipped PPO ant with its recovery behaviour (ink/lowlevel/recovery.py). Selected by env=antmaze.
defaults:
  - /schema/lowlevel/ant@_here_
  - _self_
name: ant
checkpoint: null     # null: ink/lowlevel/checkpoints/antmaze.pt
radius: 0.25
carrot: 0.6          # the ant walks on, chasing a target 0.6 cells ahead (it freezes at the edge of its 1-cell reach)
stochastic: true     # act as trained: the deterministic mean can freeze the ant in a still pose
recenter: null       # cells: farther than this from its cell's centre at a new subgoal, first walk back (null = off: 16/20 vs 14/20 with 0.35 on the U pair)
unstick_after: 120   # steps without progress toward the target before ...
unstick_steps: 20    # ... this many random actions shake the ant out of a still pose (0 = never)
