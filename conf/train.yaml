# python -m ink.train env=pointenv|pointmaze|antmaze [train.total_steps=...] [resume=false]
# Every field of ink.lowlevel.train.TrainConfig can be overridden here (env-specific values in the README).
defaults:
  - env: pointenv
  - _self_

resume: true
name: ${env.name}         # run name: resume state in logs/train/<name>/, weights in ink/lowlevel/checkpoints/<name>.pt
logs_dir: ${hydra:runtime.cwd}/logs
train:
  algo: sac               # sac, or ppo (vectorised envs)
  total_steps: 30000
  seed: 0
  arena: 8                # arena side, in maze cells
  arena_walls: 0          # random wall cells in the arena (0 = obstacle-free, the paper's set-up)
  min_goal: 0.3           # curriculum: goal distance in cells drawn in [min_goal, max_goal]
  max_goal_start: 0.6     #   max_goal grows linearly from this ...
  max_goal_end: 2.5       #   ... to this
  curriculum_fraction: 0.6  # over this fraction of training
  goal_radius: 0.25       # success radius, in cells
  episode_steps: 40
  net: [64, 64]
  learning_rate: 0.001
  batch_size: 256
  gamma: 0.95
  learning_starts: 1000   # sac only
  n_envs: 8               # ppo only
  ppo_steps: 256          # ppo only
  log_std_init: 0.0       # ppo only: initial log std of the action noise
  train_freq: 1           # sac only: env steps between updates
  gradient_steps: 1       # sac only: gradient steps per update
  obs_frame: world        # world, or heading (the ant: target and velocity in the torso's heading frame)
  shaping: 0.0            # weight of the progress reward (cells toward the goal); 0 = sparse reward
  fall_penalty: 0.0       # ant: reward on falling (ends the episode) ...
  min_up: 0.0             #   falling = flipped, or the torso's up axis z below this,
  max_height: .inf        #   or the torso above this height (a jump)
  ctrl_cost: 0.0          # weight of the squared action norm, subtracted each step
  goal_switch: 0.0        # per-step chance of a new goal mid-episode
  continue_episodes: 0.0  # chance a new episode keeps the body where and as it is (long-horizon states)
  wall_goals: 0.0         # chance an episode first aims into a wall cell (a contact then switches to a free goal)
  arena_layouts: []      # maze arenas (shipped layout names or files): env i trains in layout i mod n
  init_from: ''          # ppo only: warm-start the actor from this weights-only checkpoint (fresh critic)
  normalize: false        # running observation/return normalisation (SB3 VecNormalize; PPO on the ant)
  eval_every: 2000
  eval_episodes: 50
  checkpoint_every: 5000

hydra:
  run:
    dir: logs/train/hydra/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
