"""``python -m ink.train env=pointenv|pointmaze|antmaze``: pretrain the low level (obstacle-free, curriculum).

    python -m ink.train env=pointenv                      # SAC, ~8 min on 2 cores
    python -m ink.train env=pointmaze train.episode_steps=100
    # the ant: PPO in the heading frame with shaped reward, in three stages that resume one run
    # (ANT = the options shared by all stages; each stage reruns the command with more steps)
    ANT="name=antmaze_ant train.algo=ppo train.net=[256,256] train.learning_rate=0.0003 train.gamma=0.99 \
         train.batch_size=512 train.arena=4 train.min_goal=0.2 train.max_goal_start=0.3 train.max_goal_end=1.0 \
         train.eval_every=50000 train.eval_episodes=20 train.checkpoint_every=50000 train.obs_frame=heading \
         train.normalize=true train.log_std_init=-1.0 train.shaping=4 train.min_up=0.3 train.max_height=1.0 \
         train.ctrl_cost=0.002"
    # 1. open arena, curriculum over 1.5M steps, fall penalty 2
    python -m ink.train env=antmaze $ANT train.episode_steps=200 train.fall_penalty=2 \
        train.total_steps=1500000 train.curriculum_fraction=1.0
    # 2. two wall cells in the arena, goals that switch mid-episode or lie in a wall, fall penalty 5
    python -m ink.train env=antmaze $ANT train.episode_steps=200 train.fall_penalty=5 train.arena_walls=2 \
        train.goal_switch=0.01 train.wall_goals=0.3 train.total_steps=2100000 train.curriculum_fraction=0.3
    # 3. continued episodes (one body across many goals, as in the InK loop), longer episodes
    python -m ink.train env=antmaze $ANT train.episode_steps=300 train.fall_penalty=5 train.arena_walls=2 \
        train.goal_switch=0.02 train.wall_goals=0.3 train.continue_episodes=0.95 train.seed=5 \
        train.total_steps=3100000 train.curriculum_fraction=0.3
    # (stages 1 and 2 were stopped at those step counts from longer runs with the same curriculum
    # schedule; 45.5, 22.4 and 29.1 minutes on 2 cores, two runs sharing them)
    # 4. maze arenas, warm-started from stage 3 with a fresh critic (shipped as antmaze_stage4.pt)
    MAZE="train.algo=ppo train.net=[256,256] train.gamma=0.99 train.batch_size=512 train.min_goal=0.2 \
          train.max_goal_start=1.0 train.max_goal_end=1.0 train.eval_episodes=20 train.obs_frame=heading \
          train.normalize=true train.shaping=4 train.min_up=0.3 train.max_height=1.0 train.ctrl_cost=0.002 \
          train.episode_steps=300 train.fall_penalty=5 train.goal_switch=0.02 train.wall_goals=0.3 \
          train.continue_episodes=0.95 train.arena_layouts=[u,four_rooms,medium]"
    python -m ink.train env=antmaze name=ant_maze $MAZE train.learning_rate=0.0001 train.eval_every=100000 \
        train.checkpoint_every=100000 train.init_from=antmaze_ant train.seed=11 train.total_steps=8000000
    #    (stopped at 6.49M; its 3M snapshot won on the maze)
    # 5. stage 4 at 0.6 of the ant's torque, goals behind it, the snapshot chosen by the maze evaluation
    #    (60 runs at every checkpoint; shipped as antmaze_stage5.pt)
    python -m ink.train env=antmaze name=ant_scale06 $MAZE train.learning_rate=0.00005 train.eval_every=250000 \
        train.checkpoint_every=250000 train.turn_goals=0.3 train.init_from=antmaze_stage4 train.action_scale=0.6 \
        train.seed=37 train.total_steps=2000000 train.maze_eval_seeds=10
    # 6. the shipped ant (antmaze.pt): stage 5 at 0.7 of the torque with twice the progress reward (the
    #    later train.shaping=8 overrides the 4 in $MAZE)
    python -m ink.train env=antmaze name=ant_speed8_07 $MAZE train.learning_rate=0.00005 train.eval_every=250000 \
        train.checkpoint_every=250000 train.turn_goals=0.3 train.init_from=antmaze_stage5 train.action_scale=0.7 \
        train.shaping=8 train.seed=44 train.total_steps=1500000 train.maze_eval_seeds=10
    # the result is logs/train/<name>/<name>.{pt,json,png}; install=true copies it to
    # ink/lowlevel/checkpoints/<name>.*; to ship it as the ant, copy it to ink/lowlevel/checkpoints/antmaze.*

Resumable: rerunning the same command continues from the periodic checkpoint in
``logs/train/<name>/`` (``name`` defaults to the env). The weights-only result, its metadata and
its curve go to ``logs/train/<name>/<name>.{pt,json,png}``; weights-only snapshots of every
checkpoint to ``logs/train/<name>/snapshots/``. Only ``install=true`` copies the result over
``ink/lowlevel/checkpoints/<name>.*`` (the shipped checkpoints are never replaced otherwise).
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig

from ink.compose import USER_ERRORS, config_error, logs_dir_of, train_config, user_error
from ink.lowlevel.policy import CHECKPOINT_DIR
from ink.lowlevel.train import train
from ink.record import logs_dir_problem


def maze_evaluation(checkpoint: Path, seeds: int) -> dict[str, Any]:
    """``python -m ink.bench antmaze --checkpoint CHECKPOINT --seeds SEEDS --seed0 500000``: InK-D*
    runs over every class of the U, both directions; seeds apart from the bench's own (0, 1000, ...),
    so that the snapshot chosen here is reported on runs it was not chosen on."""
    from ink.bench.antmaze import CLASSES, evaluate
    from ink.loop.outcome import Outcome

    rows = evaluate(list(CLASSES), seeds, "dstar", [f"lowlevel.checkpoint={checkpoint}"], [], 0, seed0=500_000)
    samples = [d["first_goal_samples"] for r in rows for d in r["run_details"] if d["outcome"] == Outcome.REACHED]
    return {"runs": sum(r["runs"] for r in rows), "reached": sum(r["reached"] for r in rows),
            "flips": sum(r["flips"] for r in rows), "classes": {r["class"]: r["reached"] for r in rows},
            "samples": {r["class"]: r["samples_mean"] for r in rows},  # mean over the reached runs
            "samples_mean": float(np.mean(samples)) if samples else None}


@hydra.main(version_base=None, config_path="../conf", config_name="train")
def main(cfg: DictConfig) -> None:
    try:
        tc = train_config(cfg)
    except USER_ERRORS as exc:
        print(f"error: {user_error(exc)}", file=sys.stderr)
        sys.exit(2)
    out = Path(str(cfg.logs_dir)) / "train" / str(cfg.name)
    result = out / str(cfg.name)
    try:
        meta = train(tc, out, result, resume=bool(cfg.resume), maze_evaluation=maze_evaluation)
    except USER_ERRORS as exc:
        print(f"error: {user_error(exc)}", file=sys.stderr)
        sys.exit(2)
    print({k: meta[k] for k in ("steps", "minutes_this_run", "success_at_distance_cells")})
    print(f"checkpoint: {result}.pt, curve: {out / 'success_curve.png'}")
    if cfg.install:
        for suffix in (".pt", ".json", ".png"):
            shutil.copyfile(result.with_suffix(suffix), (CHECKPOINT_DIR / str(cfg.name)).with_suffix(suffix))
        print(f"installed as {CHECKPOINT_DIR / str(cfg.name)}.pt (used by runs whose lowlevel.checkpoint is {cfg.name})")


def cli() -> None:
    """Config errors in one line and exit 2, as ``ink.run``'s (Hydra's own dump exits 1)."""
    from ink.config import register

    register()  # the schemas, before Hydra composes (its --help too)
    problem = config_error(sys.argv[1:], "train")
    if problem:
        print(f"error: {problem}\n(`python -m ink.train --help` lists the keys)", file=sys.stderr)
        sys.exit(2)
    problem = logs_dir_problem(logs_dir_of(sys.argv[1:], "train"))
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        sys.exit(2)
    main()


if __name__ == "__main__":
    cli()
