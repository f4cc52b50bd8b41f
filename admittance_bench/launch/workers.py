"""Ctrl-C and SIGTERM in a sweep whose runs are in a launcher's worker processes.

A terminal's Ctrl-C reaches every process of the group, a ``kill`` only the parent; either way
each worker's run must end ``interrupted`` with its files, as a single run does. So the parent
(``ForwardSignals``) forwards the first SIGINT or SIGTERM to its worker processes (joblib's loky
workers, submitit's local jobs) and keeps waiting for them, and a worker
(``handle_signals_in_worker``) raises ``RunInterrupted`` once, however many copies of the signal
come (the terminal's and the parent's): its run writes its files and the task returns instead of
raising, so joblib does not kill the other workers while they write. A worker stopped so refuses
the sweep's further jobs, and the parent then exits 128 + the signal. A second signal in the
parent stops it at once.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from pathlib import Path
from types import FrameType
from typing import Any

from admittance_bench.run.status import RunInterrupted, signal_name

SIGNALS = (signal.SIGINT, signal.SIGTERM)
# worker processes by their command line (not loky's resource tracker: it outlives the sweep)
WORKER_MARKS = ("loky", "submitit")
_received_in_worker: list[str] = []


def worker_processes(parent: int | None = None) -> list[int]:
    """Direct children of ``parent`` (this process) that are launcher workers (from /proc)."""
    parent = os.getpid() if parent is None else parent
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmdline = (stat.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, IndexError, UnicodeDecodeError):
            continue
        if int(fields[1]) != parent or "resource_tracker" in cmdline:
            continue
        if any(mark in cmdline for mark in WORKER_MARKS):
            found.append(int(stat.parent.name))
    return found


class ForwardSignals:
    """The parent's SIGINT/SIGTERM handler while the launcher runs (see the module doc)."""

    def __init__(self) -> None:
        self.received: list[str] = []

    def install(self) -> ForwardSignals:
        if threading.current_thread() is threading.main_thread():
            for sig in SIGNALS:
                signal.signal(sig, self._handle)
        return self

    def _handle(self, signum: int, _frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        children = [] if self.received else worker_processes()
        if not children:  # the runs are in this process (or a second signal): stop here
            raise RunInterrupted(self.received[0] if self.received else name)
        self.received.append(name)
        print(f"admittance-bench: {name} received: the workers' runs write their files, then "
              "the sweep stops (again to stop at once)", file=sys.stderr, flush=True)  # fmt: skip
        for pid in children:
            try:
                os.kill(pid, signum)
            except ProcessLookupError:
                pass

    def raise_if_received(self) -> None:
        """After the launcher returned: the sweep was interrupted if a signal came."""
        if self.received:
            raise RunInterrupted(self.received[0])


def _worker_handler(signum: int, _frame: FrameType | None) -> None:
    if _received_in_worker:
        return  # the same interruption again (the terminal's and the parent's copy)
    _received_in_worker.append(signal.Signals(signum).name)
    raise RunInterrupted(_received_in_worker[0])


def handle_signals_in_worker() -> None:
    """Install the worker's handler; ``RunInterrupted`` if this worker was interrupted already."""
    if _received_in_worker:
        raise RunInterrupted(_received_in_worker[0])
    if threading.current_thread() is threading.main_thread():
        for sig in SIGNALS:
            signal.signal(sig, _worker_handler)


def interrupted(err: Any) -> None:
    """Note that this worker's run ended interrupted (its files are written)."""
    if not _received_in_worker:
        _received_in_worker.append(signal_name(err))
