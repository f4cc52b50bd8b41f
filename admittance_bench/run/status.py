"""How a run ends: ok, diverged, interrupted or failed, with what it had recorded until then.

- ``RunInterrupted`` is the ``KeyboardInterrupt`` that SIGTERM raises once ``handle_signals`` is
  installed, so that Ctrl-C (SIGINT) and SIGTERM take the same path: the run writes what it has,
  with status ``interrupted``, and the process stops.
- ``status_of(err)`` is the status of a run stopped by ``err`` (a loop returns the stop as a
  ``run.outcome.Stopped``, with the episode recorded up to it).
- ``config_hash`` names a resolved config (without Hydra's and the ``rerun`` flag) so that a
  re-run of a multirun can skip runs that already ended ok with the same config.
"""

from __future__ import annotations

import hashlib
import json
import signal
import threading
from collections.abc import Mapping, Sequence
from types import FrameType
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from admittance_bench.errors import DivergenceError

STATUSES = ("ok", "diverged", "interrupted", "failed")
NOT_HASHED = ("hydra", "rerun")  # keys that do not change a run's result

# exit codes of the command line: 0 every run ok, 1 a run not ok, 2 user error, 128 + signal
EXIT_NOT_OK = 1


class RunInterrupted(KeyboardInterrupt):
    """SIGTERM (or SIGINT) during a run; ``signal_name`` is "SIGINT" or "SIGTERM"."""

    def __init__(self, signal_name: str = "SIGINT"):
        super().__init__(signal_name)
        self.signal_name = signal_name

    @property
    def exit_code(self) -> int:
        return 128 + int(getattr(signal, self.signal_name, signal.SIGINT))


class RunsNotOk(Exception):
    """Runs of a launch that ended diverged or failed, their files written (exit ``EXIT_NOT_OK``).

    A launcher that runs the jobs itself (``hydra/launcher=batched``) reports them so, once all
    its jobs are done."""

    def __init__(self, statuses: Sequence[str]):
        not_ok = [s for s in statuses if s != "ok"]
        super().__init__(
            f"{len(not_ok)} of {len(statuses)} runs not ok ({', '.join(sorted(set(not_ok)))}): "
            "see their metrics.json"
        )


def _raise_interrupted(signum: int, _frame: FrameType | None) -> None:
    raise RunInterrupted(signal.Signals(signum).name)


def handle_signals() -> None:
    """SIGINT and SIGTERM raise ``RunInterrupted`` in the main thread (no-op in other threads)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_interrupted)
        signal.signal(signal.SIGINT, _raise_interrupted)


def signal_name(err: BaseException) -> str:
    return getattr(err, "signal_name", "SIGINT")


def status_of(err: BaseException) -> str:
    """The status a run stopped by ``err`` ends with."""
    if isinstance(err, DivergenceError):
        return "diverged"
    if isinstance(err, KeyboardInterrupt):
        return "interrupted"
    return "failed"


def rows(out: Mapping[str, np.ndarray], n: int, group: str) -> dict[str, np.ndarray]:
    """The first ``n`` rows of every series of a loop's preallocated ``out``, named ``group/*``."""
    return {f"{group}/{name}": np.asarray(values)[:n] for name, values in out.items()}


def run_config(cfg: DictConfig) -> dict[str, Any]:
    """The resolved config without ``hydra`` and ``rerun``: what a run's result depends on."""
    container = OmegaConf.to_container(cfg, resolve=True)
    assert isinstance(container, dict)
    return {str(k): v for k, v in container.items() if k not in NOT_HASHED}


def config_hash(cfg: DictConfig) -> str:
    """sha256 of ``run_config(cfg)`` as sorted-key JSON."""
    text = json.dumps(run_config(cfg), sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
