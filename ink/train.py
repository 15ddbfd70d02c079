"""``python -m ink.train env=pointenv``: pretrain the SAC low level (obstacle-free, curriculum).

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
    if cfg.env.name != "pointenv":
        raise SystemExit(f"training for env={cfg.env.name} is not implemented yet; use env=pointenv")
    options = OmegaConf.to_container(cfg.train, resolve=True)
    assert isinstance(options, dict)
    options["net"] = tuple(options["net"])
    tc = TrainConfig(env=cfg.env.name, resize=cfg.env.resize, noise=cfg.env.noise, **options)
    out = Path(cfg.logs_dir) / "train" / cfg.env.name
    meta = train(tc, out, CHECKPOINT_DIR / cfg.env.name, resume=cfg.resume)
    print({k: meta[k] for k in ("steps", "minutes_this_run", "success_at_distance_cells")})
    print(f"checkpoint: {CHECKPOINT_DIR / cfg.env.name}.pt, curve: {out / 'success_curve.png'}")


if __name__ == "__main__":
    main()
