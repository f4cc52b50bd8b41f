"""Peak memory of B full-stack runs in one batch (issue 6: B = 256 runs must fit in 2 GiB).

Runs ``experiment=full_stack`` for B seeds through ``full_stack.full_stack`` (both stacks of every
run, one pass of B rows each; the recorder's array logging on, the default durations unless
overridden) and prints the process's peak resident memory (``ru_maxrss``) before and after, and
the wall time:

    python experiments/benchmark/memory.py --runs 256
    python experiments/benchmark/memory.py --runs 256 experiment.full_stack.duration_s=3
"""

from __future__ import annotations

import argparse
import time

from admittance_bench.run.benchmark import peak_rss_mib
from admittance_bench.run.compose import compose_config
from admittance_bench.run.full_stack import full_stack


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=256)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("overrides", nargs="*")
    args = parser.parse_args()
    cfgs = [
        compose_config(["experiment=full_stack", f"seed={s}", *args.overrides])
        for s in range(args.runs)
    ]
    before = peak_rss_mib()
    start = time.perf_counter()
    results = full_stack(cfgs, lambda message: print(message, flush=True), args.threads)
    wall = time.perf_counter() - start
    ok = sum(not isinstance(r, BaseException) for r in results)
    print(f"{args.runs} full-stack runs ({2 * args.runs} simulations), {ok} ok, {wall:.0f} s; "
          f"peak RSS {before:.0f} MiB before, {peak_rss_mib():.0f} MiB after")  # fmt: skip


if __name__ == "__main__":
    main()
