# A stable-baselines3 model trained elsewhere (SAC / TD3 / PPO MultiInputPolicy on gymnasium-robotics'
# goal-conditioned PointMaze or AntMaze): python -m ink.run env=pointmaze lowlevel=sb3 lowlevel.path=model.zip
# Recipe: examples/sb3_pointmaze/train.py (SB3 alone). Only the model's weights are read (ink/lowlevel/sb3.py).
defaults:
  - /schema/lowlevel/sb3@_here_
  - _self_
name: sb3
path: ???               # the model's .zip
radius: 0.25            # subgoal reached within this many knowledge cells of its centre
reach: 2.0              # maze cells: the farthest subgoal it is sent (planner.subgoals=line_of_sight)
activation: null        # null: SB3's default for the algorithm (relu: SAC / TD3; tanh: PPO / A2C)
