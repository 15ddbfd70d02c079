"""A Hydra sweeper that launches a given list of jobs: ``hydra/sweeper=ink_list
hydra.sweeper.runs=FILE``, FILE a JSON list of override lists (one per job, job i = entry i).

Hydra's basic sweeper launches Cartesian products; a benchmark's runs are a list (each seed with
its own start-goal pair), so ``python -m ink.bench continuous --launcher L`` writes them to a
file and launches them with this sweeper through whatever launcher ``hydra/launcher`` names
(joblib, ray, submitit_slurm). Overrides given on the command line apply to every job.
"""


import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, List, Optional

from hydra.core.config_store import ConfigStore
from hydra.core.plugins import Plugins
from hydra.errors import HydraException
from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf


@dataclass
class ListSweeperConf:
    _target_: str = "hydra_plugins.ink_list_sweeper.list_sweeper.ListSweeper"
    runs: Optional[str] = None  # a JSON file: [[override, ...], ...], one list per job


ConfigStore.instance().store(group="hydra/sweeper", name="ink_list", node=ListSweeperConf, provider="ink")


class ListSweeper(Sweeper):
    def __init__(self, runs: Optional[str] = None) -> None:
        self.runs = runs
        self.config: Optional[DictConfig] = None
        self.launcher: Any = None
        self.hydra_context: Optional[HydraContext] = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.config, self.hydra_context = config, hydra_context
        self.launcher = Plugins.instance().instantiate_launcher(hydra_context=hydra_context,
                                                                task_function=task_function, config=config)

    def sweep(self, arguments: List[str]) -> Any:
        if not self.runs or not Path(self.runs).is_file():
            raise HydraException(f"hydra.sweeper.runs={self.runs!r}: give a JSON file holding one override list per job")
        jobs = json.loads(Path(self.runs).read_text())
        if not isinstance(jobs, list) or not all(isinstance(j, list) for j in jobs):
            raise HydraException(f"{self.runs}: expected a JSON list of override lists")
        batch = [[*arguments, *map(str, job)] for job in jobs]
        sweep_dir = Path(self.config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        self.validate_batch_is_legal(batch)
        return self.launcher.launch(batch, initial_job_idx=0)
