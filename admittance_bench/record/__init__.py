"""Rerun recordings of episodes: the only part of the package that imports ``rerun``.

``record_episode(run_dir, episode, model)`` writes ``recording.rrd``: every time series of the
episode as scalar plots on the ``sim_time`` timeline, the 3D Baxter on its body poses with the
compliant surface and the force arrow, and a default blueprint laid out like the paper's figures.
Open it with ``rerun path/recording.rrd`` (see README.md beside this file).
"""

from admittance_bench.record.layout import RecordingError, truncate
from admittance_bench.record.recorder import (
    FILENAME,
    ContactView,
    NullRecorder,
    Recorder,
    RerunRecorder,
    make_recorder,
    record_episode,
)

__all__ = [
    "FILENAME",
    "ContactView",
    "NullRecorder",
    "Recorder",
    "RecordingError",
    "RerunRecorder",
    "make_recorder",
    "record_episode",
    "truncate",
]
