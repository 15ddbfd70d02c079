# python -m ink.train env=pointenv|pointmaze|antmaze [train.total_steps=...] [resume=false] [install=true]
# Every field of ink.config.TrainConfig can be overridden as train.FIELD=VALUE; its defaults live there.
defaults:
  - /schema/train@_here_
  - lowlevel: policy     # (selected with the env; the trained policy's own settings are in train.*)
  - env: pointenv
  - _self_

resume: true            # continue from the periodic checkpoint in logs/train/<name>/
name: ${env.name}       # run name: resume state and the weights-only result in logs/train/<name>/
install: false          # true: also copy the result to ink/lowlevel/checkpoints/<name>.* (replaces a shipped one)
logs_dir: logs
train: {}

hydra:
  run:
    dir: ${logs_dir}/train/hydra/${now:%Y-%m-%d_%H-%M-%S}-${ink.pid:}
  job:
    chdir: false
