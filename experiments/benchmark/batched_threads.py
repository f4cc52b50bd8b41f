"""The batched closed loop at several batch sizes with 1 and 2 physics threads, beside bare mj_step.

The benchmark (``experiment=benchmark``) times the batched closed loop on one thread, the footing
of bare ``mj_step``. ``mujoco.batch`` releases the GIL and runs its simulations on ``nthread``
threads, so on a 2-core machine the physics can run on both cores while the controllers (compiled
kernels and numpy, called from Python) stay on one. This prints both, per simulated step, each
after a bare ``mj_step`` run of its own (same load):

    python experiments/benchmark/batched_threads.py --sizes 16 64 256 --threads 1 2
"""

from __future__ import annotations

import argparse

from admittance_bench.assets import scene_path
from admittance_bench.env.presets import plugin_config
from admittance_bench.env.sim import load_model
from admittance_bench.run.benchmark import (
    bare_mj_step_us,
    batched_closed_loop_us_per_sim_step,
    peak_rss_mib,
    stack_config,
)
from admittance_bench.run.compose import compose_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[16, 64, 256])
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    cfg = compose_config(["experiment=benchmark"])
    stack = stack_config(cfg, True)
    model = load_model(
        scene_path(cfg.scene.file), plugin_config=plugin_config(cfg.env),
        timestep=cfg.scene.timestep_s,
    )  # fmt: skip
    print(
        "| B | threads | bare mj_step [µs] | batched [µs per sim step] | × bare | peak RSS [MiB] |"
    )
    print("| ---: | ---: | ---: | ---: | ---: | ---: |")
    for size in sorted(args.sizes):
        for nthread in args.threads:
            bare, _ = bare_mj_step_us(model, str(cfg.scene.keyframe), 2000)
            timed = batched_closed_loop_us_per_sim_step(stack, size, nthread)
            wall = timed["wall_us"]
            row = f"| {size} | {nthread} | {bare:.1f} | {wall:.1f} | {wall / bare:.2f}x |"
            print(f"{row} {peak_rss_mib():.0f} |", flush=True)


if __name__ == "__main__":
    main()
