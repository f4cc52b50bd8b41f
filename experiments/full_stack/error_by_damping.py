"""Where in the environment's cycle a full-loop learner's gain error lies: by the damping C.

Usage (from the repository root, on folders of `experiment=full_stack` runs):

    PYTHONPATH=. python experiments/full_stack/error_by_damping.py RUN_DIR [RUN_DIR ...]

For every learner's stack (not the LQR's), over the evaluation window: the mean relative error of
the applied gain against the recursion (27), ‖ι_k − K_k‖ / ‖K_k‖, within bins of the damping
C(k) [N s/m] the plugin reports, and the share of the window each bin holds; mean ± std over the
runs. Eq. (76)'s damping is C = 1000 c(k), 15–315 N s/m: where it is small the force is almost
−K x, and B_e = −T/C is seen only through the small C ẋ part of the force.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml

EDGES = (0.0, 30.0, 60.0, 120.0, 200.0, 400.0)  # [N s/m]


def bins(series: dict[str, np.ndarray], eval_start_s: float) -> list[tuple[float, float]]:
    """(mean relative gain error, share of the window) per damping bin."""
    gain, lqr = series["gain"], series["gain_lqr"]
    with np.errstate(invalid="ignore", divide="ignore"):  # K_k = 0 before the first sample
        err = np.linalg.norm(gain - lqr, axis=1) / np.linalg.norm(lqr, axis=1)
    window = (series["time"] >= eval_start_s) & np.isfinite(err)
    out = []
    for lo, hi in zip(EDGES[:-1], EDGES[1:], strict=True):
        m = window & (series["damping"] >= lo) & (series["damping"] < hi)
        out.append(
            (float(err[m].mean()) if m.any() else float("nan"), float(m.sum() / window.sum()))
        )
    return out


def main(dirs: list[str]) -> None:
    rows: dict[str, list[list[tuple[float, float]]]] = {}
    for d in dirs:
        run = Path(d)
        cfg = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
        start = float(cfg["experiment"]["full_stack"]["eval_start_s"])
        data = np.load(run / "trajectories.npz")
        stacks = sorted({k.split("/")[1] for k in data if k.startswith("full_stack/")})
        for stack in stacks:
            if stack.startswith("lqr+"):
                continue
            series = {k.split("/")[-1]: data[k] for k in data if k.split("/")[1] == stack}
            rows.setdefault(stack, []).append(bins(series, start))
    heads = [f"C in [{lo:g}, {hi:g})" for lo, hi in zip(EDGES[:-1], EDGES[1:], strict=True)]
    print("| stack | " + " | ".join(heads) + " |")
    print("|---" * (len(heads) + 1) + "|")
    for stack, runs in rows.items():
        v = np.array(runs)  # (runs, bins, 2)
        cells = [
            f"{100 * np.nanmean(v[:, i, 0]):.3g} ± {100 * np.nanstd(v[:, i, 0]):.2g} % "
            f"({100 * v[:, i, 1].mean():.0f} %)"
            for i in range(len(heads))
        ]
        print(f"| {stack} ({len(runs)} runs) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
