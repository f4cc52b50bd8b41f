"""Compile the package's numba kernels into their cache before the suite runs.

The kernels are compiled on first use and cached next to their modules (``numba.njit(cache=True)``).
On a fresh clone every test process that starts before a kernel is cached compiles it again:
the two xdist workers and each command-line run of the first minutes. ``.ci/run`` runs this
script beside the type check, so that the suite starts with every kernel cached. It runs short
episodes of every loop (single and batched rows) and steps every suite task, which calls each
kernel with the argument types the runs give it. Nothing here is asserted: the tests do that.
The two halves (the torque loops, the contact loops with their compiled pass) share no kernel
that takes long to compile, so they can run in two processes at once:

    python tests/warm_kernels.py [torque] [contact]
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
# the loops of each half; the contact loops share the compiled physics-rate pass
LOOPS = {
    "torque": {"tracking": [[]]},
    "contact": {"full_stack": [[], ["clik=transpose"]], "press3d": [[]], "wipe": [[]]},
}
CONTACT_TASKS = ("contact", "press3d", "wipe")  # also with action="admittance": the contact loop


def _episodes(half: str, folder: Path) -> None:
    """Each loop once alone (the single-row physics) and once in a batch of two."""
    for part, variants in LOOPS[half].items():
        keys = SHORT[part]
        base = [f"experiment={part}", *COMMON, *(f"experiment.{part}.{k}" for k in keys)]
        for variant in variants:
            cfgs = [compose_config([*base, *variant, f"seed={s}"]) for s in (0, 1)]
            name = "_".join([part, *variant]).replace("=", "-")
            run_all(cfgs[:1], [folder / name / "single"], say=lambda _: None)
            run_all(cfgs, [folder / name / "b0", folder / name / "b1"], say=lambda _: None)


def _suite_steps(half: str) -> None:
    """Every task with the torque action, or the contact tasks with the admittance action."""
    tasks = suite.ALL_TASKS if half == "torque" else CONTACT_TASKS
    for task in tasks:
        kwargs = {"time_limit": 0.02, **({"action": "admittance"} if half == "contact" else {})}
        env = suite.load(task, task_kwargs=kwargs)
        env.reset()
        spec = env.action_spec()
        for _ in range(3):
            env.step(np.zeros(spec.shape, spec.dtype))


def main() -> None:
    halves = sys.argv[1:] or list(LOOPS)
    if not set(halves) <= set(LOOPS):
        sys.exit(f"warm_kernels: {halves} is invalid: allowed is any of {list(LOOPS)}")
    start = time.perf_counter()
    for half in halves:
        with tempfile.TemporaryDirectory(prefix="admittance-bench-warm-") as tmp:
            _episodes(half, Path(tmp))
        _suite_steps(half)
    took = time.perf_counter() - start
    print(f"warm_kernels: {' and '.join(halves)} kernels compiled in {took:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
