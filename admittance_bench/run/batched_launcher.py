"""``hydra/launcher=batched``: a multirun whose runs share a model runs as batches in one process.

The launcher composes every job's config first, groups the jobs that may share a batch
(``batched.plan``: configs that differ only in ``seed`` and controller parameters), computes each
group's MuJoCo parts together (``batched.compute_parts``: ``mujoco.batch``, at most ``max_batch``
runs per batch, the batch's physics on ``nthread`` threads), and then runs every job as Hydra's
basic launcher does (``run_job``: its folder, ``.hydra/``, the task function, ``app.run``), with
the batched parts taken from the batch (``batched.precomputed_parts``). Each job's files are
those it writes alone. Jobs that cannot share a batch run as usual, one after the other.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hydra.core.utils import JobReturn, configure_log, filter_overrides, run_job, setup_globals
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict

log = logging.getLogger(__name__)


def task_config(sweep_config: DictConfig) -> DictConfig:
    """The job's config as its task function receives it: without the ``hydra`` node."""
    container = OmegaConf.to_container(sweep_config, resolve=False)
    assert isinstance(container, dict)
    container.pop("hydra", None)
    cfg = OmegaConf.create(container)
    assert isinstance(cfg, DictConfig)
    return cfg


class BatchedLauncher(Launcher):
    """Hydra launcher: batches of jobs that share a model, in this process (see module doc)."""

    def __init__(self, nthread: int = 1, max_batch: int = 256) -> None:
        if not (isinstance(nthread, int) and nthread >= 0):
            raise ValueError(f"hydra.launcher.nthread={nthread!r}: allowed is an integer >= 0")
        if not (isinstance(max_batch, int) and max_batch >= 1):
            raise ValueError(f"hydra.launcher.max_batch={max_batch!r}: allowed is an integer >= 1")
        self.nthread, self.max_batch = nthread, max_batch
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        self.config, self.hydra_context, self.task_function = config, hydra_context, task_function

    def launch(
        self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
    ) -> Sequence[JobReturn]:
        from admittance_bench.run.app import progress
        from admittance_bench.run.batched import batchable, compute_parts, plan, precomputed_parts

        setup_globals()
        assert self.hydra_context is not None and self.config is not None
        assert self.task_function is not None
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        Path(str(self.config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
        sweep_configs = []
        for idx, overrides in enumerate(job_overrides):
            sweep_config = self.hydra_context.config_loader.load_sweep_config(
                self.config, list(overrides)
            )
            with open_dict(sweep_config):
                sweep_config.hydra.job.id = sweep_config.hydra.job.num = initial_job_idx + idx
            sweep_configs.append(sweep_config)
        tasks = [task_config(c) for c in sweep_configs]
        groups: list[list[int]] = []
        for group in plan(tasks):
            groups += [group[i : i + self.max_batch] for i in range(0, len(group), self.max_batch)]
        log.info(f"Launching {len(job_overrides)} jobs in {len(groups)} batches")
        runs: list[JobReturn] = []
        for group in groups:
            members = [tasks[i] for i in group]
            results: list[dict[str, Any]] = [{} for _ in members]
            if batchable(members[0]) and len(members) > 1:
                results = compute_parts(members, progress, self.nthread)
            with precomputed_parts(members, results):
                for i in group:
                    lst = " ".join(filter_overrides(job_overrides[i]))
                    log.info(f"\t#{initial_job_idx + i} : {lst}")
                    runs.append(
                        run_job(
                            hydra_context=self.hydra_context,
                            task_function=self.task_function,
                            config=sweep_configs[i],
                            job_dir_key="hydra.sweep.dir",
                            job_subdir_key="hydra.sweep.subdir",
                        )
                    )
                    configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        return runs
