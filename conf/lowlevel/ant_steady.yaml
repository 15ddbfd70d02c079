# The steadier ant for long walks (gymnasium-robotics' Medium and Large, env.layout=gr_medium|gr_large):
# the stage-5 ant (0.6 of the ant's torque; ink/lowlevel/checkpoints/antmaze_stage5.pt) acting
# deterministically, with lowlevel=ant's unsticking. Slower than lowlevel=ant, and it falls less on
# those mazes: 3 flips in 320 runs against 7 in 160 (docs/results.md "AntMaze at benchmark scale").
defaults:
  - ant
  - _self_
name: ant_steady
checkpoint: antmaze_stage5
stochastic: false
