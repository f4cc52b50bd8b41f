"""The single closed loop's cost against bare ``mj_step``, robust to a host whose speed drifts.

``experiment=benchmark`` times bare ``mj_step`` once and the closed loop later; on a shared host
whose speed drifts between the two, the ratio drifts with it. This script repeats (bare
``mj_step``, one single closed-loop episode of the benchmark, bare ``mj_step`` again) and divides
each episode's CPU time per physics step by the mean of the two bare steps around it, then prints
the median over the repetitions. Run it in two environments in alternation (e.g. two checkouts'
virtual environments) to compare two versions of the code in the same conditions:

    python experiments/benchmark/single_ratio.py --repeats 5 --label new
"""

from __future__ import annotations

import argparse
import statistics

from admittance_bench.assets import scene_path
from admittance_bench.env.sim import load_model
from admittance_bench.run import benchmark
from admittance_bench.run.compose import compose_config
from admittance_bench.run.outcome import Stopped


def _timed(stack):  # type: ignore[no-untyped-def]
    result = benchmark.time_stack(stack, benchmark._quiet)
    if isinstance(result, Stopped):
        raise result.error  # the timed run stopped: its own error, not a failed unpacking
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="episodes timed (default 5)")
    parser.add_argument("--label", default="", help="a name printed with the result")
    args = parser.parse_args()
    cfg = compose_config(["experiment=benchmark", "recorder=off"])
    stack = benchmark.stack_config(cfg, False)
    model = load_model(scene_path(cfg.scene.file), timestep=cfg.scene.timestep_s)
    steps, _ = benchmark.physics_steps(stack)
    _timed(stack)  # compiled kernels loaded, caches warm
    ratios = []
    for _ in range(args.repeats):
        _, before = benchmark.bare_mj_step_us(model, "home", 2000)
        _, cpu, _ = _timed(stack)
        _, after = benchmark.bare_mj_step_us(model, "home", 2000)
        ratios.append(1e6 * cpu / steps / ((before + after) / 2))
    spread = ", ".join(f"{r:.2f}" for r in ratios)
    print(f"{args.label} single closed loop / bare mj_step (CPU): median "
          f"{statistics.median(ratios):.2f}x ({spread})")  # fmt: skip


if __name__ == "__main__":
    main()
