"""``hydra/launcher=batched``: a multirun whose runs share a model runs as batches in one process.

The launcher composes every job's config, groups the jobs that may share a batch (``plan``:
configs that differ only in ``seed`` and controller parameters, at most ``max_batch`` per batch),
makes each job's folder and ``.hydra/`` as Hydra's basic launcher does (``run_job``), and runs each
batch with ``app.run_all`` (the physics on ``nthread`` threads). Each job's files are those it
writes alone; a job's return value is its metrics.

With ``n_jobs`` > 1 each batch is split into ``n_jobs`` equal chunks that run in worker processes
(joblib's loky backend, as ``hydra/launcher=joblib``): batching and processes stack.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.core.singleton import Singleton
from hydra.core.utils import (
    JobReturn,
    JobStatus,
    configure_log,
    filter_overrides,
    run_job,
    setup_globals,
)
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict

from admittance_bench.launch import workers
from admittance_bench.launch.folders import RunLock
from admittance_bench.report import sweep
from admittance_bench.run import status
from admittance_bench.run.app import run_all
from admittance_bench.run.plan import plan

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

    def __init__(self, nthread: int = 1, max_batch: int = 256, n_jobs: int = 1) -> None:
        if not (isinstance(nthread, int) and nthread >= 0):
            raise ValueError(f"hydra.launcher.nthread={nthread!r}: allowed is an integer >= 0")
        if not (isinstance(max_batch, int) and max_batch >= 1):
            raise ValueError(f"hydra.launcher.max_batch={max_batch!r}: allowed is an integer >= 1")
        if not (isinstance(n_jobs, int) and (n_jobs >= 1 or n_jobs == -1)):
            raise ValueError(
                f"hydra.launcher.n_jobs={n_jobs!r} is invalid: allowed is an integer >= 1, "
                "or -1 for every core"
            )
        if n_jobs == -1:  # joblib's convention: every core
            from admittance_bench.launch.launcher_checks import cores

            n_jobs = cores()
        self.nthread, self.max_batch, self.n_jobs = nthread, max_batch, n_jobs
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        self.config, self.hydra_context, self.task_function = config, hydra_context, task_function
        self.kept = KeptConfigs(hydra_context.config_loader)

    def _sweep_config(self, overrides: Sequence[str]) -> DictConfig:
        """The job's config: the one the sweeper composed to validate the batch, if kept."""
        assert self.config is not None and self.hydra_context is not None
        return self.kept.pop(overrides) or self.kept.compose(self.config, overrides)

    def launch(
        self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
    ) -> Sequence[JobReturn]:
        setup_globals()
        assert self.hydra_context is not None and self.config is not None
        assert self.task_function is not None
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        Path(str(self.config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
        sweep_configs = []
        for idx, overrides in enumerate(job_overrides):
            sweep_config = self._sweep_config(overrides)
            with open_dict(sweep_config):
                sweep_config.hydra.job.id = sweep_config.hydra.job.num = initial_job_idx + idx
            sweep_configs.append(sweep_config)
        tasks = [task_config(c) for c in sweep_configs]
        chunks: list[list[int]] = []
        for group in plan(tasks, self.max_batch):
            chunks += split(group, self.n_jobs)
        log.info(
            f"Launching {len(job_overrides)} jobs in {len(chunks)} batches"
            + (f" on {self.n_jobs} processes" if self.n_jobs > 1 else "")
        )
        for i, overrides in enumerate(job_overrides):
            log.info(f"\t#{initial_job_idx + i} : {' '.join(filter_overrides(overrides))}")
        self.kept.clear()  # nothing of it goes to the workers
        self.swept = sweep.swept_keys(job_overrides)  # named in each run's printed header
        jobs = [[(sweep_configs[i], tasks[i]) for i in chunk] for chunk in chunks]
        if self.n_jobs == 1:
            done = [self._run_chunk(chunk) for chunk in jobs]
        else:
            from joblib import Parallel, delayed

            state = Singleton.get_state()
            done = Parallel(n_jobs=self.n_jobs, backend="loky")(
                delayed(_worker)(self, chunk, state) for chunk in jobs
            )
        order = {i: (c, k) for c, chunk in enumerate(chunks) for k, i in enumerate(chunk)}
        returns = [done[c][k] for c, k in (order[i] for i in range(len(job_overrides)))]
        report_not_ok(returns)
        return returns

    def _run_chunk(
        self, chunk: Sequence[tuple[DictConfig, DictConfig]], in_worker: bool = False
    ) -> list[JobReturn]:
        """One batch: each job's folder and ``.hydra/`` as ``run_job`` makes them, then
        ``run_all`` over the batch with every folder locked (``RunLock``); each job's return
        value is its metrics (a bug: the error). In a worker process (``in_worker``) a Ctrl-C or
        SIGTERM ends the batch's runs interrupted with their files, and the chunk returns (see
        ``launch.workers``): the parent then stops the sweep."""
        assert self.hydra_context is not None and self.config is not None
        runs: list[JobReturn] = []
        for sweep_config, _ in chunk:
            runs.append(
                run_job(
                    hydra_context=self.hydra_context,
                    task_function=_job_folder,
                    config=sweep_config,
                    job_dir_key="hydra.sweep.dir",
                    job_subdir_key="hydra.sweep.subdir",
                )
            )
            configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        cfgs = [task for _, task in chunk]
        folders = [str(ret.return_value) for ret in runs]
        swept: set[str] = getattr(self, "swept", set())
        labels = [sweep.job_label(list(c.hydra.overrides.task), swept) for c, _ in chunk]
        try:
            if in_worker:
                workers.handle_signals_in_worker()  # raises if the sweep is stopping: no new run
            with ExitStack() as locks:
                for folder in folders:
                    locks.enter_context(RunLock(folder, "hydra.sweep.dir"))
                metrics = run_all(
                    cfgs, folders, nthread=self.nthread, max_batch=len(cfgs), labels=labels
                )
        except KeyboardInterrupt as err:  # the runs' files say interrupted
            if not in_worker:
                raise
            workers.interrupted(err)
            for ret in runs:
                ret.return_value, ret.status = {"status": "interrupted"}, JobStatus.COMPLETED
            return runs
        except Exception as err:  # a bug: every file is written; Hydra reports it
            for ret in runs:
                ret.return_value, ret.status = err, JobStatus.FAILED
            return runs
        for ret, m in zip(runs, metrics, strict=True):
            ret.return_value, ret.status = m, JobStatus.COMPLETED
        return runs


def report_not_ok(returns: Sequence[JobReturn]) -> None:
    """When every job completed but some ended diverged or failed, the first of them returns
    ``RunsNotOk`` (which the sweeper raises once all jobs are done): the command exits 1."""
    if not all(ret.status == JobStatus.COMPLETED for ret in returns):
        return  # a bug: the sweeper raises it
    statuses = [str(ret.return_value.get("status", "failed")) for ret in returns]
    for ret, state in zip(returns, statuses, strict=True):
        if state != "ok":
            ret.return_value, ret.status = status.RunsNotOk(statuses), JobStatus.FAILED
            return


def _job_folder(cfg: DictConfig) -> str:
    """The task of ``run_job`` while the launcher prepares a job: its output folder."""
    return str(HydraConfig.get().runtime.output_dir)


class KeptConfigs:
    """The sweep configs Hydra's sweeper composes to validate a batch, kept for the launcher.

    The basic sweeper composes every job's config (``load_sweep_config``) before it calls
    ``launch``, which composes each again (≈ 0.1 s a job, a quarter of a batched run's cost).
    This wraps the loader's ``load_sweep_config`` to keep the configs by their overrides (at most
    ``limit``), so that ``launch`` takes them instead. The same function of the same arguments
    gives the same config; a job not kept is composed as usual. Pickled (to a worker process),
    it keeps none of the configs.
    """

    def __init__(self, loader: Any, limit: int = 4096) -> None:
        self.loader, self.limit = loader, limit
        self.configs: dict[tuple[str, ...], DictConfig] = {}
        loader.load_sweep_config = _LoadAndKeep(self)

    def compose(self, master_config: DictConfig, overrides: Sequence[str]) -> DictConfig:
        """The loader's own ``load_sweep_config`` (its class's, not the wrapper)."""
        cfg: DictConfig = type(self.loader).load_sweep_config(
            self.loader, master_config=master_config, sweep_overrides=list(overrides)
        )
        return cfg

    def pop(self, overrides: Sequence[str]) -> DictConfig | None:
        return self.configs.pop(tuple(overrides), None)

    def clear(self) -> None:
        self.configs.clear()

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "configs": {}}


class _LoadAndKeep:
    """The loader's ``load_sweep_config`` while ``KeptConfigs`` is on: compose, then keep."""

    def __init__(self, kept: KeptConfigs) -> None:
        self.kept = kept

    def __call__(self, master_config: DictConfig, sweep_overrides: list[str]) -> DictConfig:
        cfg = self.kept.compose(master_config, sweep_overrides)
        if len(self.kept.configs) < self.kept.limit:
            self.kept.configs[tuple(sweep_overrides)] = cfg
        return cfg


def split(group: Sequence[int], parts: int) -> list[list[int]]:
    """``group`` in at most ``parts`` contiguous chunks of sizes differing by at most one."""
    parts = max(1, min(parts, len(group)))
    size, extra = divmod(len(group), parts)
    out, start = [], 0
    for p in range(parts):
        stop = start + size + (p < extra)
        out.append(list(group[start:stop]))
        start = stop
    return out


def _worker(
    launcher: BatchedLauncher, chunk: Sequence[tuple[DictConfig, DictConfig]], state: Any
) -> list[JobReturn]:
    """A chunk in a worker process, with Hydra's global state of the parent."""
    setup_globals()
    Singleton.set_state(state)
    return launcher._run_chunk(chunk, in_worker=True)
