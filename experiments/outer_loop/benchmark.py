"""Time per control step (act + update) of each outer-loop controller, single run and batched.

Model-level environment of eq. (76) at the paper's rate; the environment step is not timed.
Numbers are wall-clock on the machine it runs on (no assertions anywhere), median over repeats.
Run:  PYTHONPATH=. python experiments/outer_loop/benchmark.py
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from model_loop import paper_env  # noqa: E402

from admittance_bench.control.admittance import augmented_system  # noqa: E402
from admittance_bench.control.outer import (  # noqa: E402
    CriticController,
    FixedController,
    IdentifiedController,
    LQRController,
)

G = 0.98


def step_time_us(make, n_runs: int, steps: int, warmup: int = 50) -> float:
    """Mean time of act + update per control step [us] (the environment step excluded)."""
    env = paper_env(0.05)
    ctrl = make(env)
    ctrl.reset(n_runs, 0)
    rng = np.random.default_rng(0)
    chi = np.zeros((n_runs, 2))
    spent = 0.0
    for k in range(warmup + steps):
        if k % 50 == 0:
            chi[:, 1] = rng.standard_normal(n_runs)
        t0 = time.perf_counter()
        f = ctrl.act(chi, k)
        A, B = augmented_system(*env(k), G)
        t1 = time.perf_counter()
        chi_next = np.einsum("bij,bj->bi", A, chi) + np.einsum("bij,bj->bi", B, f)
        t2 = time.perf_counter()
        ctrl.update(chi, f, chi_next, k)
        t3 = time.perf_counter()
        if k >= warmup:
            spent += (t1 - t0) + (t3 - t2)
        chi = chi_next
    return 1e6 * spent / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    makers = {
        "lqr (recursion 27)": lambda env: LQRController(env),
        "lqr (frozen DARE)": lambda env: LQRController(env, mode="dare"),
        "critic": lambda env: CriticController(),
        "identified (recursion)": lambda env: IdentifiedController(
            regressors="full", time_order=0, forgetting=0.75
        ),
        "fixed": lambda env: FixedController([[0.35, -0.53]]),
    }
    print(f"steps: {args.steps}, median of {args.repeats} repeats; act + update per control step")
    b = args.batch
    print(f"\n| controller | B = 1 [us/step] | B = {b} [us/step] | B = {b} [us/(run step)] |")
    print("|---|---|---|---|")
    for name, make in makers.items():
        # The DARE is re-solved at every sample of a varying environment: fewer steps suffice.
        steps = max(20, args.steps // 20) if "DARE" in name else args.steps
        t1 = np.median([step_time_us(make, 1, steps) for _ in range(args.repeats)])
        tb = np.median([step_time_us(make, args.batch, steps) for _ in range(args.repeats)])
        print(f"| {name} | {t1:.1f} | {tb:.1f} | {tb / args.batch:.2f} |", flush=True)


if __name__ == "__main__":
    main()
