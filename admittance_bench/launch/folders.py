"""Output folders: writable before anything is made, and one process at a time in each.

``check_writable(key, path)`` (``admittance_bench.outputs``) finds the deepest part of ``path``
that exists and makes (and removes) a temporary folder there, so a path through a file, into
``/proc`` or a read-only mount fails in one line before Hydra creates a folder, leaving nothing.
``RunLock`` holds an exclusive ``fcntl.flock`` on the run folder itself for the run's duration: a
second process writing the same folder refuses in one line instead of overwriting the first one's
files. The lock is on the folder's descriptor, so it leaves no file, and the kernel drops it when
the process ends (even on SIGKILL).
"""

from __future__ import annotations

import errno
import fcntl
import os
from pathlib import Path

from admittance_bench.errors import ConfigError
from admittance_bench.outputs import check_writable

__all__ = ["RunLock", "check_writable"]


class RunLock:
    """An exclusive, non-blocking ``flock`` on the folder ``run_dir`` (made if missing)."""

    def __init__(self, run_dir: str | Path, key: str = "hydra.run.dir") -> None:
        self.run_dir, self.key = Path(run_dir), key
        self.fd: int | None = None

    def acquire(self) -> RunLock:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.run_dir, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise ConfigError(
                    f"{self.key}={self.run_dir} is invalid: another admittance-bench process is "
                    "writing this run folder; allowed is a folder no running process writes "
                    "(wait for it, or choose another hydra.run.dir / hydra.sweep.dir)"
                ) from None
            raise
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor releases the lock
            self.fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
