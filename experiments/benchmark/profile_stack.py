"""Where the closed loop's time goes: cProfile of one benchmark episode, in µs per physics step.

Usage: ``python experiments/benchmark/profile_stack.py [--top N] [--batch B] [override ...]``
(Hydra overrides, e.g. ``inner=rbfnn`` or ``experiment.benchmark.task=press3d``). Runs the
episode of ``experiment=benchmark`` (the loop of ``experiment.benchmark.task``, recorder logging
on) for B runs at once (seeds seed .. seed + B − 1; B = 1: one MjData) once to warm up and once
under cProfile, and prints the functions with the largest own time (``tottime``) and their
cumulative time, each divided by the episode's B × physics steps. The profiler inflates Python
calls, so read the shares, not the absolute numbers; the benchmark itself
(``admittance-bench experiment=benchmark``) runs without it.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from admittance_bench.run.benchmark import closed_loop_pass, physics_steps, stack_config
from admittance_bench.run.compose import compose_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=15, help="functions listed, by time")
    parser.add_argument("--batch", type=int, default=1, help="B runs in one pass")
    parser.add_argument(
        "--cpu", action="store_true",
        help="profile the process's CPU time (time.process_time) instead of the wall clock: on a "
        "shared host the wall clock charges the time other processes take to whatever runs",
    )  # fmt: skip
    parser.add_argument("overrides", nargs="*", help="the app's KEY=VALUE overrides")
    args = parser.parse_args()
    cfg = stack_config(compose_config(["experiment=benchmark", *args.overrides]), True)
    cfgs = []
    for b in range(args.batch):
        run = cfg.copy()
        run.seed = int(cfg.seed) + b
        cfgs.append(run)
    steps = physics_steps(cfg)[0] * args.batch
    closed_loop_pass(cfgs, lambda message: None)  # warm-up: imports, first compilation
    profile = cProfile.Profile(time.process_time) if args.cpu else cProfile.Profile()
    clock = time.process_time if args.cpu else time.perf_counter
    start = clock()
    profile.enable()
    closed_loop_pass(cfgs, lambda message: None)
    profile.disable()
    wall = clock() - start
    stats = pstats.Stats(profile)
    rows = sorted(stats.stats.items(), key=lambda item: item[1][2], reverse=True)  # type: ignore[attr-defined]
    print(f"one episode of {args.batch} runs, {steps} physics steps in all, "
          f"{1e6 * wall / steps:.1f} us/step under cProfile"
          f"{' (CPU time)' if args.cpu else ''}")  # fmt: skip
    print(f"{'own us/step':>12} {'cum us/step':>12} {'calls/step':>10}  function")
    for (path, line, name), (_, calls, own, cum, _) in rows[: args.top]:
        where = f"{path.split('/admittance_bench/')[-1]}:{line}({name})"
        print(f"{1e6 * own / steps:12.2f} {1e6 * cum / steps:12.2f} {calls / steps:10.3f}  {where}")


if __name__ == "__main__":
    main()
