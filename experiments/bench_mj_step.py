"""Wall-clock time of one ``mj_step`` for the Baxter scenes (median over repeated runs).

Usage: ``python experiments/bench_mj_step.py [--steps N] [--repeats R]``. Each run resets to the
``home`` keyframe and times N consecutive ``mj_step`` calls (the arm, unactuated, falls under
gravity); runs of the scenes are interleaved and the figure is the median over R runs of the time
per step. ``scene_contact.xml (in contact)`` starts with the compliant surface 1 cm behind the hand
tip, so the plugin pushes from the first step. Prints one line per scene, with its ratio to the
bare ``scene.xml`` measured in the same process.
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco

from admittance_bench.assets import scene_path
from admittance_bench.plugin import load_model


class _Case:
    def __init__(self, name: str, in_contact: bool) -> None:
        self.label = name + (" (in contact)" if in_contact else "")
        self.model = load_model(scene_path(name))
        self.data = mujoco.MjData(self.model)
        self.home = self.model.key("home").id
        self.in_contact = in_contact
        self.runs: list[float] = []

    def run(self, steps: int) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.home)
        if self.in_contact:
            self.data.mocap_pos[0, 0] = 0.79  # the hand tip is at x = 0.80 at home
        start = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(self.model, self.data)
        self.runs.append((time.perf_counter() - start) / steps * 1e6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="mj_step calls per timing")
    parser.add_argument("--repeats", type=int, default=31, help="timings; the median is printed")
    args = parser.parse_args()
    cases = [
        _Case("scene.xml", False),
        _Case("scene_contact.xml", False),
        _Case("scene_contact.xml", True),
    ]
    for _ in range(args.repeats):  # interleaved, so load changes on the machine hit every case
        for case in cases:
            case.run(args.steps)
    bare = statistics.median(cases[0].runs)
    print(
        f"mj_step, median of {args.repeats} runs x {args.steps} steps, MuJoCo {mujoco.__version__}"
    )
    for case in cases:
        us = statistics.median(case.runs)
        print(f"  {case.label:<32} {us:8.2f} us/step   ({us / bare:5.2f} x scene.xml)")


if __name__ == "__main__":
    main()
