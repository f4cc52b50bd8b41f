"""A recording written whole or not at all: a temporary file in the target's folder, renamed to
the target when the block that logs into it succeeds."""

from __future__ import annotations

import os
import tempfile
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb


@contextmanager
def saved_recording(
    target: Path, blueprint: rrb.Blueprint, application_id: str, name: str | None = None
) -> Iterator[rr.RecordingStream]:
    """A recording stream saved to ``target`` (named ``name``, by default its folder's name) when
    the block succeeds, with the permissions ``open`` would give; nothing is left otherwise."""
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".recording.", suffix=".rrd.tmp")
    os.close(fd)
    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    try:
        rec.save(tmp, default_blueprint=blueprint)
        rec.send_recording_name(name or target.parent.resolve().name)
        yield rec
        rec.flush()
        rec.disconnect()  # closes the file sink and writes the footer, synchronously
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp's 0o600 -> what open() would have given
        os.replace(tmp, target)
    except BaseException:
        rec.disconnect()
        Path(tmp).unlink(missing_ok=True)
        raise
