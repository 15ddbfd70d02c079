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
righting: antmaze_righting  # the recovery from a fall (ink/lowlevel/righting.py; ink/lowlevel/checkpoints/antmaze_righting.json: no torque for 40 steps, then full-torque sine gaits); null: a fall past the side ends the run
right_below: 0.8     # up-z (1 upright, 0 on its side) below which the recovery takes the body (caught at 0.8, 6 of 8 real falls stood up again; at 0.5, 3 of 8: docs/lowlevel.md) ...
right_until: 0.85    # ... and hands it back once it stands this upright for 20 steps (above right_below: no hand-over at once again)
right_for: 1600      # steps of righting (every gait of the order once: 16 x 100) after which, the ant still down, the run fails (at 400, 4 of 320 large-maze runs ended so; at 1600, those 4 got up)
