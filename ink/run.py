"""Hydra entry point: one InK run, recorded as an MCAP trace.

    python -m ink.run                          # D* on the default grid world
    python -m ink.run planner=astar env.world=v:4:2

The trace goes to the Hydra run directory and is copied to ``logs/run.mcap`` (the latest run),
also when the run fails or is interrupted.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from ink.agent import Agent
from ink.belief import named_belief, world_from_spec
from ink.envs.grid import GridEnv
from ink.envs.layouts import load_layout
from ink.envs.pointenv import PointEnv
from ink.grid import GridMap, parse_ascii
from ink.lowlevel.continuous import MonitoredExecutor, ScriptedController
from ink.lowlevel.discrete import DiscreteMove
from ink.lowlevel.policy import PolicyController
from ink.planners import make_planner
from ink.search import UNREACHABLE, distance_field
from ink.trace import TraceWriter

PACKAGES = ("ink", "numpy", "hydra-core", "mcap", "rerun-sdk", "mujoco", "gymnasium", "gymnasium-robotics",
            "torch", "stable-baselines3")


def run_metadata(cfg: DictConfig) -> dict[str, dict[str, str]]:
    """Resolved config, package versions and git commit, for the trace's MCAP metadata."""
    versions = {}
    for p in PACKAGES:
        try:
            versions[p] = importlib_metadata.version(p)
        except importlib_metadata.PackageNotFoundError:
            versions[p] = "not installed"
    try:
        root = Path(__file__).resolve().parent.parent
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=5)
        commit = rev.stdout.strip() if rev.returncode == 0 else "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True,
                               timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit, dirty = "unknown", ""
    return {
        "config": {"yaml": OmegaConf.to_yaml(cfg, resolve=True)},
        "versions": versions,
        "git": {"commit": commit, "dirty": str(bool(dirty))},
    }


def grid_world(env_cfg: DictConfig) -> np.ndarray:
    """The true wall grid of the grid env: from ``map_file`` or a world spec."""
    if env_cfg.get("map_file"):
        path = Path(hydra.utils.to_absolute_path(env_cfg.map_file))
        if not path.is_file():
            raise FileNotFoundError(f"env.map_file={env_cfg.map_file}: no such file")
        return parse_ascii(path.read_text())
    return world_from_spec(str(env_cfg.world), tuple(env_cfg.shape))


def build_grid(env_cfg: DictConfig) -> tuple[GridEnv, tuple[int, int], tuple[int, int]]:
    walls = grid_world(env_cfg)
    start, goal = tuple(env_cfg.start), tuple(env_cfg.goal)
    env = GridEnv(walls, start, goal)
    if distance_field(walls, goal)[start[1], start[0]] >= UNREACHABLE:
        raise ValueError(f"the goal {goal} is unreachable from the start {start} in this world: "
                         "change env.world / env.map_file or the start and goal")
    return env, start, goal


def planner_kwargs(cfg: DictConfig, shape: tuple[int, int]) -> dict[str, Any]:
    """Planner options from the config; a ``belief`` name becomes the belief set on the grid's shape."""
    kw = OmegaConf.to_container(cfg.planner, resolve=True)
    assert isinstance(kw, dict)
    kw.pop("name")
    if kw.get("belief") is not None:
        if cfg.env.name != "grid":
            raise ValueError(f"planner.belief={kw['belief']} is a prior over grid worlds; on env={cfg.env.name} "
                             "use InK-BWTS with generated belief sets (planner.belief=null)")
        kw["belief"] = named_belief(str(kw["belief"]), shape, tuple(cfg.env.start), tuple(cfg.env.goal))
    return kw


def build_maze(env_cfg: DictConfig) -> tuple[Any, tuple[int, int], tuple[int, int]]:
    """A continuous maze env (pointenv, pointmaze, antmaze) and its start and goal knowledge cells.

    ``env.start`` / ``env.goal`` are maze cells (default: the first and last free cell)."""
    layout = load_layout(str(env_cfg.layout))
    if env_cfg.name == "pointenv":
        env: Any = PointEnv(layout, env_cfg.resize, env_cfg.noise, resolution=env_cfg.resolution)
    else:
        from ink.envs.mujoco import MuJoCoMaze

        env = MuJoCoMaze(layout, "point" if env_cfg.name == "pointmaze" else "ant", resolution=env_cfg.resolution)
    free = layout.free_cells()
    r = int(env_cfg.resolution)
    start = tuple(env_cfg.start) if env_cfg.start is not None else free[0]
    goal = tuple(env_cfg.goal) if env_cfg.goal is not None else free[-1]
    layout.check(start, goal)
    return env, (start[0] * r, start[1] * r), (goal[0] * r, goal[1] * r)


def build_lowlevel(cfg: DictConfig) -> Any:
    ll = cfg.lowlevel
    if ll.name == "scripted":
        controller: Any = ScriptedController(ll.gain, ll.damping)
    elif ll.name == "policy":
        controller = PolicyController(str(ll.checkpoint), carrot=ll.get("carrot"),
                                      stochastic=bool(ll.get("stochastic", False)), seed=cfg.get("seed", 0))
    else:
        raise ValueError(f"unknown lowlevel {ll.name!r}: use lowlevel=policy or lowlevel=scripted")
    return MonitoredExecutor(controller, ll.radius, ll.stall_steps, ll.budget, recenter=ll.get("recenter"),
                             unstick_steps=int(ll.get("unstick_steps") or 0), seed=cfg.get("seed", 0))


def free_cells(env: Any) -> list[tuple[int, int]]:
    """The env's free knowledge-map cells ``(x, y)``, row by row (the grid's or the maze's, refined)."""
    walls = env.abstraction.refine(env.layout.walls) if hasattr(env, "abstraction") else env.walls
    return [(int(x), int(y)) for y, x in np.argwhere(~walls)]


def goal_sequence(env: Any, start: tuple[int, int], goal: tuple[int, int], n: int, seed: int) -> list[tuple[int, int]]:
    """The first goal, then ``n - 1`` random free cells (knowledge cells)."""
    goals = [goal]
    if n > 1:
        free = free_cells(env)
        rng = np.random.default_rng(seed)
        goals += [free[rng.integers(len(free))] for _ in range(n - 1)]
    return goals


def execute(cfg: DictConfig, trace_path: Path) -> dict[str, Any]:
    if cfg.env.name == "grid":
        env, start, goal = build_grid(cfg.env)
        lowlevel: Any = DiscreteMove()
    elif cfg.env.name in ("pointenv", "pointmaze", "antmaze"):
        if cfg.env.name == "antmaze" and cfg.lowlevel.name == "scripted":
            raise ValueError("lowlevel=scripted drives point envs only; the ant needs lowlevel=policy (its trained checkpoint)")
        env, start, goal = build_maze(cfg.env)
        lowlevel = build_lowlevel(cfg)
    else:
        raise ValueError(f"env {cfg.env.name!r} is not available; use grid, pointenv, pointmaze or antmaze")
    planner = make_planner(cfg.planner.name, **planner_kwargs(cfg, env.grid_shape))
    results = []
    with TraceWriter(trace_path, run_metadata(cfg)) as trace:
        agent = Agent(env, planner, lowlevel, GridMap.unknown(env.grid_shape), trace.emit, cfg.step_cap)
        obs, _ = env.reset(seed=cfg.seed, options={"start": start, "goal": goal})
        for i, g in enumerate(goal_sequence(env, start, goal, int(cfg.goals), int(cfg.seed))):
            obs, result = agent.run_goal(obs, g, goal_index=i)
            results.append(result)
            if not result.reached:
                break
    last = results[-1]
    return {"outcome": last.outcome, "goals_reached": sum(r.reached for r in results), "goals": int(cfg.goals),
            "steps": last.steps, "samples": last.samples, "first_goal_samples": results[0].samples,
            "seconds": round(sum(r.seconds for r in results), 4)}


def publish(trace_path: Path, logs_dir: Path) -> Path:
    """Copy the trace to ``logs/run.mcap`` atomically (readers never see half a file)."""
    logs_dir.mkdir(parents=True, exist_ok=True)
    latest = logs_dir / "run.mcap"
    tmp = logs_dir / ".run.mcap.tmp"
    shutil.copyfile(trace_path, tmp)
    os.replace(tmp, latest)
    return latest


@hydra.main(version_base=None, config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> None:
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    trace_path = out_dir / cfg.trace_name
    try:
        summary = execute(cfg, trace_path)
        print(f"{cfg.planner.name} on {cfg.env.name}: {summary}")
    finally:
        if trace_path.exists():
            latest = publish(trace_path, Path(cfg.logs_dir))
            print(f"trace: {trace_path} (latest: {latest})")


if __name__ == "__main__":
    main()
