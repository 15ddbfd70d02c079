"""``python -m ink.train env=pointenv|pointmaze|antmaze``: pretrain the low level (obstacle-free, curriculum).

    python -m ink.train env=pointenv                      # SAC, ~8 min on 2 cores
    python -m ink.train env=pointmaze train.episode_steps=100
    python -m ink.train env=antmaze train.algo=ppo train.total_steps=1000000 train.episode_steps=200 \
        train.net=[256,256] train.learning_rate=0.0003 train.gamma=0.99 train.max_goal_start=0.3 \
        train.max_goal_end=1.0 train.min_goal=0.2 train.batch_size=512 train.arena=4 train.eval_every=50000 \
        train.eval_episodes=20 train.checkpoint_every=50000
    # ... then resumed to 1.5M steps with 3 random wall cells in the arena (the shipped ant):
    python -m ink.train env=antmaze <same options> train.total_steps=1500000 train.arena_walls=3


Resumable: rerunning the same command continues from the periodic checkpoint in
``logs/train/<env>/``. The weights-only result goes to ``ink/lowlevel/checkpoints/<env>.pt``.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from ink.lowlevel.policy import CHECKPOINT_DIR
from ink.lowlevel.train import TrainConfig, train


@hydra.main(version_base=None, config_path="../conf", config_name="train")
def main(cfg: DictConfig) -> None:
    options = OmegaConf.to_container(cfg.train, resolve=True)
    assert isinstance(options, dict)
    options["net"] = tuple(options["net"])
    point = {"resize": cfg.env.resize, "noise": cfg.env.noise} if cfg.env.name == "pointenv" else {}
    tc = TrainConfig(env=cfg.env.name, **point, **options)
    out = Path(cfg.logs_dir) / "train" / cfg.name
    meta = train(tc, out, CHECKPOINT_DIR / cfg.name, resume=cfg.resume)
    print({k: meta[k] for k in ("steps", "minutes_this_run", "success_at_distance_cells")})
    print(f"checkpoint: {CHECKPOINT_DIR / cfg.name}.pt, curve: {out / 'success_curve.png'}")


if __name__ == "__main__":
    main()
