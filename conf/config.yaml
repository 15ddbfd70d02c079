# python -m ink.run [planner=astar|dstar] [env=grid] [env.world=h:3:5] [seed=0]
defaults:
  - planner: dstar
  - env: grid
  - _self_

seed: 0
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
