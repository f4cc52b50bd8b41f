"""How much of the modified reference's motion the hand follows, by frequency band.

Usage (from the repository root, on folders of `experiment=full_stack` runs, best with
`experiment.full_stack.exploration=reference`, whose dither gives x_r a broad spectrum):

    PYTHONPATH=. python experiments/full_stack/passband.py RUN_DIR [RUN_DIR ...]

For every learner's stack, over the evaluation window: the rms ratio of the spectra of the hand's
one-step change x_{k+1} − x_k and of the reference's x_r,{k+1} − x_r,k (the position loop: the
smoothing filter, CLIK and the inner torque loop) in bands of frequency [Hz]; mean ± std over
the runs.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml

BANDS = ((0.0, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 5.0), (5.0, 10.0), (10.0, 20.0))  # [Hz]


def gains(x: np.ndarray, x_r: np.ndarray, period: float) -> list[float]:
    """|FFT(Δx)| / |FFT(Δx_r)| in rms over each band."""
    X, R = np.fft.rfft(np.diff(x)), np.fft.rfft(np.diff(x_r))
    freq = np.fft.rfftfreq(x.size - 1, period)
    out = []
    for lo, hi in BANDS:
        m = (freq >= lo) & (freq < hi)
        out.append(float(np.sqrt(np.mean(np.abs(X[m]) ** 2) / np.mean(np.abs(R[m]) ** 2))))
    return out


def main(dirs: list[str]) -> None:
    rows: dict[str, list[list[float]]] = {}
    for d in dirs:
        run = Path(d)
        cfg = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
        start = float(cfg["experiment"]["full_stack"]["eval_start_s"])
        period = float(cfg["env"]["period_s"])
        data = np.load(run / "trajectories.npz")
        for stack in sorted({k.split("/")[1] for k in data if k.startswith("full_stack/")}):
            if stack.startswith("lqr+"):
                continue
            get = {key: data[f"full_stack/{stack}/{key}"] for key in ("x", "x_r", "time")}
            window = get["time"] >= start
            rows.setdefault(stack, []).append(gains(get["x"][window], get["x_r"][window], period))
    heads = [f"{lo:g}–{hi:g} Hz" for lo, hi in BANDS]
    print("| stack | " + " | ".join(heads) + " |")
    print("|---" * (len(heads) + 1) + "|")
    for stack, runs in rows.items():
        v = np.array(runs)
        cells = [f"{v[:, i].mean():.3g} ± {v[:, i].std():.2g}" for i in range(len(heads))]
        print(f"| {stack} ({len(runs)} runs) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
