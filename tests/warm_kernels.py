"""Compile the package's numba kernels into their cache before the suite runs.

The kernels are compiled on first use and cached next to their modules (``numba.njit(cache=True)``).
On a fresh clone every test process that starts before a kernel is cached compiles it again:
the two xdist workers and each command-line run of the first minutes. ``.ci/run`` runs this
script beside the type check, so that the suite starts with every kernel cached. It runs short
episodes of every loop (single and batched rows) and steps every suite task, which calls each
kernel with the argument types the runs give it. Nothing here is asserted: the tests do that.

    python tests/warm_kernels.py
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")  # no rendering here

import numpy as np  # noqa: E402

from admittance_bench import suite  # noqa: E402
from admittance_bench.run.app import run_all  # noqa: E402
from admittance_bench.run.compose import compose_config  # noqa: E402

COMMON = ["recorder=off", "experiment.record_timings=false"]
SHORT = {
    "tracking": ["duration_s=0.1", "eval_start_s=0.05"],
    "full_stack": ["settle_s=0.05", "duration_s=0.1", "eval_start_s=0.05"],
    "press3d": ["settle_s=0.05", "duration_s=0.1", "eval_start_s=0.05"],
    "wipe": ["settle_s=0.05", "duration_s=0.1", "eval_start_s=0.05"],
}
# the options whose kernels differ: the inner loops and CLIK (on tracking and full_stack)
VARIANTS = {
    "tracking": [[]],
    "full_stack": [[], ["clik=transpose"]],
    "press3d": [[]],
    "wipe": [[]],
}


def _episodes(folder: Path) -> None:
    """Each loop once alone (the single-row physics) and once in a batch of two."""
    for part, keys in SHORT.items():
        base = [f"experiment={part}", *COMMON, *(f"experiment.{part}.{k}" for k in keys)]
        for variant in VARIANTS[part]:
            cfgs = [compose_config([*base, *variant, f"seed={s}"]) for s in (0, 1)]
            name = "_".join([part, *variant]).replace("=", "-")
            run_all(cfgs[:1], [folder / name / "single"], say=lambda _: None)
            run_all(cfgs, [folder / name / "b0", folder / name / "b1"], say=lambda _: None)


def _suite_steps() -> None:
    """Every task, with both actions where the task has two."""
    for task in suite.ALL_TASKS:
        two = task in ("contact", "press3d", "wipe")
        for action in ("torque", "admittance") if two else ("torque",):
            kwargs = {"time_limit": 0.02, **({"action": action} if action != "torque" else {})}
            env = suite.load(task, task_kwargs=kwargs)
            env.reset()
            spec = env.action_spec()
            for _ in range(3):
                env.step(np.zeros(spec.shape, spec.dtype))


def main() -> None:
    start = time.perf_counter()
    which = sys.argv[1:] or ["episodes", "suite"]
    if "episodes" in which:
        with tempfile.TemporaryDirectory(prefix="admittance-bench-warm-") as tmp:
            _episodes(Path(tmp))
    if "suite" in which:
        _suite_steps()
    print(f"warm_kernels {which}: {time.perf_counter() - start:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
