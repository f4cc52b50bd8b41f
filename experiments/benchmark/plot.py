"""Bar chart of a benchmark run: cost per physics step as a multiple of bare ``mj_step``.

Usage: ``python experiments/benchmark/plot.py RUN_DIR [--out benchmark.png]``, RUN_DIR being the
folder of an ``admittance-bench experiment=benchmark`` run (its ``metrics.json``). Our bars are
read from the run; robosuite's are the comparison point quoted in issue 6 (robosuite 1.5 with
MuJoCo 3.3, Baxter two-arm lift, operational-space controller, measured on the same kind of
2-core machine; not measured here), drawn hatched. The dashed lines are the issue's goals.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# issue 6: robosuite 1.5 per physics step, as a multiple of its own bare mj_step
ROBOSUITE = {"robosuite OSC,\ncontrol at 20 Hz": 7.0, "robosuite OSC,\ncontrol every step": 16.0}
GOALS = {"single goal (10x)": 10.0, "batched goal (2x)": 2.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="an experiment=benchmark run folder")
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).with_name("benchmark.png"),
        help="the PNG written",
    )  # fmt: skip
    args = parser.parse_args()
    block = json.loads((args.run_dir / "metrics.json").read_text())["benchmark"]
    bare = block["bare_mj_step_us"]
    ours = {
        "ours, single\n(recorder logging)": block["ratio_single_to_bare"],
        "ours, single\n(no logging)": block["closed_loop_unrecorded_us_per_step"] / bare,
    }
    if block.get("ratio_batched_to_bare") is not None:
        ours[f"ours, batched\nB = {block['batch_size']}"] = block["ratio_batched_to_bare"]
    names = [*ours, *ROBOSUITE]
    values = [*ours.values(), *ROBOSUITE.values()]
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    n_ours, n_ref = len(ours), len(ROBOSUITE)
    colors = ["tab:blue"] * n_ours + ["white"] * n_ref
    bars = ax.bar(
        names, values, color=colors, edgecolor="tab:gray", hatch=[""] * n_ours + ["//"] * n_ref
    )
    ax.bar_label(bars, fmt="%.1fx")
    for (label, goal), style in zip(GOALS.items(), ("--", ":"), strict=True):
        ax.axhline(goal, color="tab:red", linestyle=style, linewidth=1, label=label)
    ax.set_ylabel("cost per physics step / bare mj_step")
    ax.set_title(
        f"Fig. 1 closed loop vs bare mj_step ({bare:.1f} us/step), "
        f"{block['scene']}, MuJoCo {block['mujoco_version']}",
        fontsize=9,
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
