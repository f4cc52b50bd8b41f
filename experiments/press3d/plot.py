"""One figure of a press3d or wipe run: per stack, the normal force against the admittance's
target, the friction, and the hand's path on the surface against its reference.

    python experiments/press3d/plot.py RUN_DIR OUT.png

RUN_DIR is a run folder of ``experiment=press3d`` or ``experiment=wipe`` (its trajectories.npz).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from admittance_bench.run.surface_task import tangents  # noqa: E402


def main(run_dir: str, out: str) -> None:
    data = np.load(Path(run_dir) / "trajectories.npz")
    stacks = sorted({k.rsplit("/", 1)[0] for k in data if k.endswith("/force_N")})
    fig, axes = plt.subplots(len(stacks), 2, figsize=(11, 3.2 * len(stacks)), squeeze=False)
    for row, stack in zip(axes, stacks, strict=True):
        t = data[f"{stack}/time"]
        row[0].plot(t, data[f"{stack}/force_N"], label="normal force f [N]")
        row[0].plot(t, data[f"{stack}/force_target_N"], lw=0.8, label="target f* [N]")
        row[0].plot(
            t, np.linalg.norm(data[f"{stack}/friction_vec_N"], axis=1), label="|friction| [N]"
        )
        row[0].set(title=stack, xlabel="t [s]", ylabel="[N]")
        row[0].legend(fontsize=7)
        n = data[f"{stack}/surface_normal"][0]
        t1, t2 = tangents(n)
        start = data[f"{stack}/path_ref"][0]
        for key, style in (("path_ref", "--"), ("hand_pos", "-")):
            p = data[f"{stack}/{key}"] - start
            row[1].plot(1e3 * (p @ t1), 1e3 * (p @ t2), style, label=key)
        row[1].set(xlabel="along t1 [mm]", ylabel="along t2 [mm]", title="on the surface")
        row[1].axis("equal")
        row[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
