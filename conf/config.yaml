# python -m ink.run [planner=astar|dstar|bwts|bamcp|exact] [env=grid|pointenv] [lowlevel=policy|scripted] [goals=N]
defaults:
  - planner: dstar
  - env: grid
  - lowlevel: policy     # continuous envs only (policy | scripted); the grid env moves one cell per step
  - _self_

seed: 0
goals: 1                # goals in sequence (the knowledge map is kept between them); >1 = random goals
step_cap: null          # high-level actions per goal before the episode fails; null = 10 x cells
logs_dir: ${hydra:runtime.cwd}/logs   # logs/run.mcap is refreshed after every run
trace_name: trace.mcap  # written inside the Hydra run directory

hydra:
  run:
    dir: logs/runs/${now:%Y-%m-%d}/${now:%H-%M-%S}-${hydra:runtime.choices.planner}-${hydra:runtime.choices.env}
  sweep:
    dir: logs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
  job:
    chdir: false
