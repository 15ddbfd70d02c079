# python -m ink.run [planner=astar|dstar|bwts|bamcp|exact] [env=grid|pointenv|pointmaze|antmaze]
#                   [lowlevel=policy|ant|scripted] [goals=N] [seed=S]     (python -m ink.run --help)
# Types and value checks: ink/config.py (RunConfig and one schema per group option).
defaults:
  - /schema/run@_here_
  - planner: dstar
  - lowlevel: policy     # continuous envs only; env=antmaze selects lowlevel=ant (the grid moves one cell per step)
  - env: grid
  - _self_

seed: 0                 # the one seed of a run: env noise, low level, planner and random goals derive from it (ink.build.Seeds)
goals: 1                # goals in sequence (the knowledge map is kept between them); >1 = random goals after the first
revisit: false          # after the sequence, start again from the first start and reach the first goal (the bench's "after N goals")
step_cap: null          # high-level actions per goal before the episode fails; null = 10 x cells
logs_dir: logs          # logs/run.mcap is refreshed after every run (relative to the working directory)
trace_name: trace.mcap  # written inside the Hydra run directory
rrd: false              # also write the rerun view of the trace, logs/run.rrd (costs a second or two at the end)
visual: true            # the trace's visual channels: what `rerun logs/run.mcap` and Foxglove draw (ink/trace/visual.py)

hydra:
  run:
    dir: ${logs_dir}/runs/${now:%Y-%m-%d}/${now:%H-%M-%S}-${ink.pid:}-${hydra:runtime.choices.planner}-${hydra:runtime.choices.env}  # the process id: runs started together get their own
  sweep:
    dir: ${logs_dir}/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}-${ink.pid:}
    subdir: ${hydra:job.num}
  job:
    chdir: false
  help:
    app_name: ink.run
    template: |-
      python -m ink.run: one InK run (a symbolic planner over a knowledge map, a low level, a monitor),
      recorded as an MCAP trace.

      Usage: python -m ink.run [GROUP=OPTION ...] [KEY=VALUE ...]      (-m: a sweep, e.g. seed=0,1,2)

      Examples:
        python -m ink.run                                     D* Lite on the grid world h:3:5
        python -m ink.run planner=bwts planner.belief=hv      BWTS with the W_hv prior
        python -m ink.run planner=bwts env=antmaze            InK-BWTS in AntMaze U (shipped PPO ant)
        python -m ink.run env=pointenv env.layout=hard goals=75 seed=3
        python -m ink.run -m planner=dstar,bwts seed=0,1      a sweep; one trace per job

      Traces: the Hydra run directory (logs/runs/DATE/TIME-PID-PLANNER-ENV/trace.mcap) and logs/run.mcap
      (the latest run). Read one with: python -m replay logs/run.mcap

      Exit status: 0 every goal reached; 1 internal error (a bug: traceback shown, the trace says
      'error'); 2 usage error (bad config, file or world); 3 no path to the goal; 4 step cap hit;
      5 the low level failed (the ant fell); 6 the trace could not be written (disk full);
      130 interrupted (Ctrl-C); 143 terminated (SIGTERM).

      == Config groups (GROUP=OPTION) ==
      planner: ${ink.options:planner}
      env: ${ink.options:env}
      lowlevel: ${ink.options:lowlevel}      (the continuous envs; env=antmaze selects ant)

      == Config (override any key with KEY=VALUE) ==
      $CONFIG
