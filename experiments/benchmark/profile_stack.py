"""Where the closed loop's time goes: cProfile of one benchmark episode, in µs per physics step.

Usage: ``python experiments/benchmark/profile_stack.py [--top N] [override ...]`` (Hydra
overrides, e.g. ``inner=rbfnn``). Runs the episode of ``experiment=benchmark`` (the full stack,
recorder logging on) once to warm up and once under cProfile, and prints the functions with the
largest own time (``tottime``) and their cumulative time, each divided by the episode's physics
steps. The profiler inflates Python calls, so read the shares, not the absolute numbers; the
benchmark itself (``admittance-bench experiment=benchmark``) runs without it.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

from admittance_bench.run.benchmark import physics_steps, stack_config, time_stack
from admittance_bench.run.compose import compose_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument("overrides", nargs="*")
    args = parser.parse_args()
    cfg = stack_config(compose_config(["experiment=benchmark", *args.overrides]), True)
    steps, _ = physics_steps(cfg)
    time_stack(cfg, lambda message: None)  # warm-up: imports, first compilation
    profile = cProfile.Profile()
    profile.enable()
    wall, _, _ = time_stack(cfg, lambda message: None)
    profile.disable()
    stats = pstats.Stats(profile)
    rows = sorted(stats.stats.items(), key=lambda item: item[1][2], reverse=True)  # type: ignore[attr-defined]
    print(f"one episode, {steps} physics steps, {1e6 * wall / steps:.0f} us/step under cProfile")
    print(f"{'own us/step':>12} {'cum us/step':>12} {'calls/step':>10}  function")
    for (path, line, name), (_, calls, own, cum, _) in rows[: args.top]:
        where = f"{path.split('/admittance_bench/')[-1]}:{line}({name})"
        print(f"{1e6 * own / steps:12.1f} {1e6 * cum / steps:12.1f} {calls / steps:10.2f}  {where}")


if __name__ == "__main__":
    main()
