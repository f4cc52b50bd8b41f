"""The closed loop of Fig. 1 batched: what one simulated step costs at batch size B.

``batched_closed_loop_us_per_sim_step(cfg, B)`` runs the benchmark's full-stack episode
(``benchmark.stack_config``: ``settle_s`` + ``episode_s``, the recorder's array logging on) for B
runs at once (seeds ``seed`` … ``seed`` + B − 1, the proposed stack ``outer`` + ``inner``: critic
+ CLIK + PRBFNN + contact plugin + sensors) through ``batched_stack.run_stacks_batched``, and
divides its whole wall time (set-up included, as for the single run) by B × its physics steps.
"""

from __future__ import annotations

import time
from typing import Any

from omegaconf import DictConfig

from admittance_bench.run.batched_stack import run_stacks_batched


def batched_closed_loop_us_per_sim_step(
    cfg: DictConfig, batch_size: int, nthread: int = 1
) -> dict[str, Any]:
    """Time one batched episode of the full-stack config ``cfg`` (already the benchmark's).

    Returns wall and CPU µs per simulated physics step (``wall_us``, ``cpu_us``), the number of
    runs that ended ok (``runs_ok``) and the physics steps per run (``physics_steps``).
    """
    from admittance_bench.run.benchmark import physics_steps

    n_steps, _ = physics_steps(cfg)
    cfgs = []
    for b in range(int(batch_size)):
        run = cfg.copy()
        run.seed = int(cfg.seed) + b
        cfgs.append(run)
    wall, cpu = time.perf_counter(), time.process_time()
    results = run_stacks_batched(cfgs, _quiet, stacks=(("outer", "inner"),), nthread=nthread)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    sim_steps = int(batch_size) * n_steps
    return {
        "wall_us": 1e6 * wall / sim_steps,
        "cpu_us": 1e6 * cpu / sim_steps,
        "runs_ok": sum(not isinstance(r[0], str) for r in results),
        "physics_steps": n_steps,
        "nthread": nthread,
    }


def _quiet(message: str) -> None:
    """The timed episodes print nothing."""
