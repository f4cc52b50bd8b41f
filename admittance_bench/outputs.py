"""Output locations checked before any work starts: a folder or a file that can be written.

``check_writable(key, path)`` finds the deepest part of ``path`` that exists and makes (and
removes) a temporary folder there, so a path through a file, into ``/proc`` or a read-only mount
fails in one line (``ConfigError`` naming ``key``) and leaves nothing behind.
``check_writable_file`` does the same for a file's folder, and refuses a path that is a folder.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from admittance_bench.errors import ConfigError

ALLOWED = "allowed is a folder that can be created and written"
ALLOWED_FILE = "allowed is a file path whose folder can be created and written"


def check_writable(key: str, path: str | Path, allowed: str = ALLOWED) -> None:
    """``ConfigError`` naming ``key=path`` unless ``path`` is (or can be made) a writable folder."""
    _check_folder(key, path, Path(path), allowed)


def _check_folder(key: str, path: str | Path, folder: Path, allowed: str) -> None:
    target = folder
    existing = target
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"{key}={path} is invalid: {existing} is a file, not a folder; {allowed}")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".write-check-", dir=existing))
    except OSError as err:
        reason = os.strerror(err.errno) if err.errno else str(err)
        raise ConfigError(f"{key}={path} is invalid: {existing} cannot be written ({reason}); "
                          f"{allowed}") from None  # fmt: skip


def check_writable_file(key: str, path: str | Path) -> None:
    """``ConfigError`` naming ``key=path`` unless a file can be written at ``path`` (its folder
    made if missing); an existing file there would be replaced."""
    target = Path(path)
    if target.is_dir():
        raise ConfigError(f"{key}={path} is invalid: it is a folder; {ALLOWED_FILE}")
    _check_folder(key, path, target.parent, ALLOWED_FILE)
