# The shipped PPO ant (stage 6: 0.7 of the ant's torque) with its recovery behaviour
# (ink/lowlevel/ant.py). Selected by env=antmaze. The figures in comments: docs/lowlevel.md and docs/results.md "AntMaze U".
defaults:
  - /schema/lowlevel/ant@_here_
  - _self_
name: ant
checkpoint: null     # null: ink/lowlevel/checkpoints/antmaze.pt
radius: 0.25         # cells: reached within this of the subgoal's centre (0.4 with unsticking after 40: fewer samples on one seed set, 2 flips on another)
carrot: 0.6          # the ant walks on, chasing a target 0.6 cells ahead (null, its 1-cell reach: stage-5 ant 138/140 and more samples)
stochastic: true     # act as trained (stage-4 ant, deterministic: 15/20 against 18/20 on the U's end-to-end pair both ways)
threads: 1           # torch threads for the policy's inference: 1 keeps parallel runs (sweeps, benches' jobs) from oversubscribing the cores; a lone run is no faster with more (README "Installing, the lock and CI")
unstick_after: 120   # steps without progress toward the target before ...
unstick_steps: 20    # ... this many steps unstick it (0 = never): the walker aimed half a cell off at random (stage-5 ant 139/140; uniform random actions gave 136/140: docs/lowlevel.md)
min_progress: 0.02   # cells: nearer the target than the best so far by less than this is no progress (counts toward unstick_after)
righting: null       # the righting policy (ink/lowlevel/righting.py; a train.task=right checkpoint); null: a fall past the side ends the run
right_below: 0.5     # up-z (1 upright, 0 on its side) below which it takes the body: walking never tipped past 0.56 in the 312 reached large-maze runs
right_for: 400       # steps of righting after which, the ant still down, the run fails
