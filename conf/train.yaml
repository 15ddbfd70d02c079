# python -m ink.train env=pointenv [train.total_steps=30000] [resume=false]
defaults:
  - env: pointenv
  - _self_

resume: true
logs_dir: ${hydra:runtime.cwd}/logs
train:
  total_steps: 30000
  seed: 0
  net: [64, 64]
  learning_rate: 0.001
  gamma: 0.95
  episode_steps: 40
  max_goal_end: 2.5

hydra:
  run:
    dir: logs/train/hydra/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
