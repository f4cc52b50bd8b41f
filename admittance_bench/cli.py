"""The ``admittance-bench`` command: a thin Hydra 1.3 application around ``run(cfg)``.

Everything the command does is in ``admittance_bench.run.app.run``, which tests call directly with
a composed config; this module only finds the config folder, registers the typed schemas, checks
every job of the command line before Hydra creates a folder (``launch.preflight``), turns a user
error into one line on stderr and exit code 2, and makes SIGTERM stop a run as Ctrl-C does.
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path
from typing import Any, NoReturn

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from admittance_bench.assets import config_dir
from admittance_bench.config.schema import register_schemas
from admittance_bench.errors import AdmittanceBenchError
from admittance_bench.launch.folders import RunLock

# the process that ran main(); a task function called in another process is a worker's
_MAIN_PID: int | None = None

# statuses of the runs this process ran (the basic launcher runs every job in this process)
_STATUSES: list[str] = []


def _fail(message: str) -> NoReturn:
    print(f"admittance-bench: error: {message}", file=sys.stderr, flush=True)
    raise SystemExit(2)


# run folders this process holds the lock of (``launch.folders.RunLock``), by path
_LOCKS: dict[Path, RunLock] = {}


def _lock(run_dir: Path, key: str) -> RunLock | None:
    """Lock ``run_dir`` for this process; None if it holds the lock already."""
    run_dir = run_dir.resolve()
    if run_dir in _LOCKS:
        return None
    lock = _LOCKS[run_dir] = RunLock(run_dir, key)
    try:
        return lock.acquire()
    except BaseException:
        del _LOCKS[run_dir]
        raise


def _interrupted(name: str) -> NoReturn:
    """Exit 128 + the signal after an interruption (the runs' metrics.json say interrupted)."""
    from admittance_bench.run.status import RunInterrupted  # here so that `--help` stays fast

    print(f"admittance-bench: interrupted ({name}): metrics.json says so", file=sys.stderr)
    raise SystemExit(RunInterrupted(name).exit_code) from None


def _unlock(lock: RunLock | None) -> None:
    if lock is not None:
        lock.release()
        _LOCKS.pop(lock.run_dir, None)


def _swept_label(hydra_cfg: Any) -> str:
    """A job's overrides of the keys its sweep varies (``env=slow``), read from the sweep's
    ``multirun.yaml``; every override of the job where that cannot be read."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    from admittance_bench.report import sweep

    task = [str(o) for o in hydra_cfg.overrides.task]
    try:
        typed = OmegaConf.load(Path(hydra_cfg.sweep.dir) / "multirun.yaml").hydra.overrides.task
        parsed = OverridesParser.create().parse_overrides([str(o) for o in typed])
    except (OSError, OmegaConfBaseException, HydraException):
        return sweep.job_label(task, None)
    keys = {o.get_key_element().lstrip("+~") for o in parsed if o.is_sweep_override()}
    return sweep.job_label(task, keys - {"seed"})


def _hydra_task(cfg: DictConfig) -> None:
    from hydra.types import RunMode

    from admittance_bench.launch import workers
    from admittance_bench.run import status
    from admittance_bench.run.app import run  # imported here so `--help` stays fast

    in_worker = _MAIN_PID != os.getpid()  # a launcher's worker process (joblib, submitit)
    if in_worker:
        workers.handle_signals_in_worker()  # raises if the sweep is stopping: no new run
    else:
        status.handle_signals()
    hydra_cfg = HydraConfig.get()
    run_dir = Path(hydra_cfg.runtime.output_dir)
    key = "hydra.sweep.dir" if hydra_cfg.mode == RunMode.MULTIRUN else "hydra.run.dir"
    lock = None
    try:
        lock = _lock(run_dir, key)  # held until the run's files are written
        label = _swept_label(hydra_cfg) if hydra_cfg.mode == RunMode.MULTIRUN else ""
        metrics = run(cfg, run_dir, label)
    except KeyboardInterrupt as err:
        if not in_worker:
            raise
        # its files say interrupted; the worker returns, so that its process (and every other
        # worker's) is not killed while another run is still writing; the parent then stops
        workers.interrupted(err)
        _STATUSES.append("interrupted")
        return
    except AdmittanceBenchError as err:
        _fail(str(err))
    except Exception:
        _STATUSES.append("failed")
        raise  # a bug: metrics.json says failed; Hydra runs the other jobs, then reports it
    finally:
        _unlock(lock)
    _STATUSES.append(str(metrics.get("status", "failed")))


def main() -> None:
    """Entry point of ``admittance-bench``.

    Exit codes: 0 every run ok, 1 a run ended diverged or failed (its files are written), 2 a
    user error (one line, nothing run), 128 + the signal number after Ctrl-C or SIGTERM.
    """
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from admittance_bench.launch import preflight, workers
    from admittance_bench.run import status

    global _MAIN_PID
    _MAIN_PID = os.getpid()
    register_schemas()
    # our launcher files (configs/hydra/launcher/) name the plugins' schemas on purpose
    warnings.filterwarnings(
        "ignore",
        message=r"(?s).*validated against ConfigStore schema with the same name",
        category=UserWarning,
    )
    argv = sys.argv[1:]
    user_wants_traceback = "HYDRA_FULL_ERROR" in os.environ
    status.handle_signals()
    try:
        preflight.check_command_line(argv)  # every job, before any folder exists
    except AdmittanceBenchError as err:
        _fail(str(err))
    except (HydraException, OmegaConfBaseException) as err:
        if user_wants_traceback:
            raise
        _fail(preflight.one_line(err))
    except KeyboardInterrupt as err:
        raise SystemExit(status.RunInterrupted(status.signal_name(err)).exit_code) from None
    folder = preflight.last_output_folder
    if folder is not None and folder[0] == "hydra.run.dir" and Path(folder[1]).is_dir():
        try:  # an existing run folder: locked before Hydra writes its record (.hydra/) there
            _lock(Path(folder[1]), folder[0])
        except AdmittanceBenchError as err:
            _fail(str(err))
    # Hydra raises instead of printing its multi-line report, so that it is one line here
    os.environ.setdefault("HYDRA_FULL_ERROR", "1")
    task = hydra.main(config_path=str(config_dir()), config_name="config", version_base="1.3")
    forwarding = workers.ForwardSignals().install()  # to the launcher's worker processes
    try:
        task(_hydra_task)()
        forwarding.raise_if_received()
    except BrokenPipeError:  # `admittance-bench --help | head`: the reader has gone
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        raise SystemExit(0) from None
    except status.RunsNotOk as err:  # hydra/launcher=batched: its runs' statuses
        if forwarding.received:  # the runs ended interrupted in the launcher's workers
            _interrupted(forwarding.received[0])
        print(f"admittance-bench: {err}", file=sys.stderr)
        raise SystemExit(status.EXIT_NOT_OK) from None
    except AdmittanceBenchError as err:  # a user error found while a launcher ran the runs
        _fail(str(err))
    except KeyboardInterrupt as err:
        _interrupted(status.signal_name(err))
    except (HydraException, OmegaConfBaseException) as err:
        if user_wants_traceback:
            raise
        _fail(preflight.one_line(err, argv))
    not_ok = [s for s in _STATUSES if s != "ok"]
    if not_ok:
        print(
            f"admittance-bench: {len(not_ok)} of {len(_STATUSES)} runs not ok "
            f"({', '.join(sorted(set(not_ok)))}): see their metrics.json",
            file=sys.stderr,
        )
        raise SystemExit(status.EXIT_NOT_OK)


if __name__ == "__main__":
    main()
