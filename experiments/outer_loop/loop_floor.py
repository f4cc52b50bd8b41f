"""What the full loop gives a learner: model (4) against the loop's own logged x, f.

Usage (run from the repository root, on folders of `experiment=full_stack` runs on env=paper):

    PYTHONPATH=. python experiments/outer_loop/loop_floor.py RUN_DIR [RUN_DIR ...]
    PYTHONPATH=. python experiments/outer_loop/loop_floor.py --model RUN_DIR [RUN_DIR ...]

For every stack of every run (its trajectories.npz), in the outer loop's scaled units
(x / ell, f / (force_scale ell)), over the transitions it learns from (in contact at both
samples):

- ``residual``: rms of x_{k+1} − (A_e(k) x_k + B_e(k) f_k) with the environment's true model (4),
  over the rms of the one-step change x_{k+1} − x_k (what (a, b) must explain);
- ``cond``: the median, over windows of 25 samples, of the smallest over the largest singular
  value of the column-normalized regressors [x, f] (1: independent, 0: collinear);
- ``reach``: std of the sample-to-sample change of the measured force over the std of the
  exploration e_k = f*_k − iota_k chi_k (f*_k recovered from the integral reading of x_r; only
  for ``reference=integral`` with ``exploration=force``, blank otherwise);
- ``ident b``: rms relative error of b from the time-local exponentially weighted least-squares
  fit of x' = a x + b f of ``outer=identified`` on the loop's own data, the best over the time
  orders 0, 1, 2 and the forgetting factors 0.5, 0.8, 0.9, 0.95, 0.98 (the best any such fit
  of these data gets), scored from 2 s on;
- ``excitation``: how much the force varies apart from the position, the quantity a Q-function's
  H_ff and H_xf are fitted from: the median, over windows of 25 samples, of the std of f after
  its least-squares fit on [x, 1] (at the model level, where f is the learner's own choice, it
  is about the exploration's std: ``--model`` reads `experiment=admittance` runs instead);
- ``contact``: fraction of the samples in contact.

Note that the learners of `experiment.full_stack.transitions=averaged` (the default) learn from
the period's means, for which model (4) holds to rounding; ``residual`` and ``ident b`` describe
the transitions between the sample instants (``transitions=sampled``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import yaml
from omegaconf import OmegaConf

from admittance_bench.control.outer.env_row import EnvRowFit
from admittance_bench.env.presets import discrete_sequence


def floor(series: dict[str, np.ndarray], A_e: np.ndarray, B_e: np.ndarray, ell: float,
          k_f: float, x_max: float, integral: bool = True) -> dict[str, float]:  # fmt: skip
    x, f, f_n = series["x"] / ell, series["force"] / ell, series["force_N"]
    touch = f_n < 0.0
    both = touch[:-1] & touch[1:]
    step = (x[1:] - x[:-1])[both]
    res = (x[1:] - A_e[:-1] * x[:-1] - B_e[:-1] * f[:-1])[both]
    ratios = []
    for s in range(0, len(x) - 25, 25):
        m = both[s : s + 25]
        if m.sum() >= 12:
            X = np.stack([x[s : s + 25][m], f[s : s + 25][m]], 1)
            sv = np.linalg.svd(X / np.linalg.norm(X, axis=0), compute_uv=False)
            ratios.append(sv[-1] / sv[0])
    reach = float("nan")  # lqr: no exploration; other readings: f* is not recoverable
    if integral:
        x_r, gain, x_d = series["x_r"], series["gain"], series["x_d"]
        f_star = series["force"] - np.diff(x_r, prepend=x_r[0]) / k_f  # normalized units
        e = f_star - (gain[:, 0] * series["x"] + gain[:, 1] * x_d)
        free = (x_r > x_r.min() + 1e-9) & (x_r < x_max - 1e-9)  # x_r not at a bound
        e, df = e[1:][free[1:]], np.diff(series["force"])[free[1:]]
        reach = float(df.std() / e.std()) if e.std() > 1e-9 else reach
    best = np.inf
    scored = series["time"] >= 2.0
    for order in (0, 1, 2):
        for beta in (0.5, 0.8, 0.9, 0.95, 0.98):
            fit, errs = EnvRowFit(1, order, beta), []
            for k in np.flatnonzero(both):
                fit.add(x[k : k + 1], f[k : k + 1], x[k + 1 : k + 2])
                if fit.samples[0] > 50 and scored[k]:
                    b = fit.at(fit.theta(), 0.0)[1][0]
                    errs.append((b - B_e[k]) / abs(B_e[k]))
            if errs:
                best = min(best, float(np.sqrt(np.mean(np.square(errs)))))
    return {
        "excitation": excitation(x, f),
        "residual": float(np.sqrt(np.mean(res**2)) / np.sqrt(np.mean(step**2))),
        "cond": float(np.median(ratios)),
        "reach": reach,
        "ident b": best,
        "contact": float(touch.mean()),
    }


def excitation(x: np.ndarray, f: np.ndarray, width: int = 25) -> float:
    """Median over windows of the std of f beyond its least-squares fit on [x, 1]."""
    spread = []
    for s in range(0, len(x) - width, width):
        X = np.stack([x[s : s + width], np.ones(width)], axis=1)
        coef, *_ = np.linalg.lstsq(X, f[s : s + width], rcond=None)
        spread.append(float(np.std(f[s : s + width] - X @ coef)))
    return float(np.median(spread))


def model_level(dirs: list[str]) -> None:
    """The excitation column for `experiment=admittance` runs, from their evaluation window."""
    rows: dict[str, list[float]] = {}
    for d in dirs:
        run = Path(d)
        cfg = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
        start = float(cfg["experiment"]["admittance"]["eval_start_s"])
        data = np.load(run / "trajectories.npz")
        for stack in sorted({k.split("/")[1] for k in data if k.startswith("admittance/")}):
            x, f, t = (data[f"admittance/{stack}/{key}"] for key in ("x", "force", "time"))
            window = t >= start
            rows.setdefault(stack, []).append(excitation(x[window], f[window]))
    print("| stack | excitation |")
    print("|---|---|")
    for stack, v in rows.items():
        print(f"| {stack} ({len(v)} runs) | {np.mean(v):.3g} ± {np.std(v):.2g} |")


def main(dirs: list[str]) -> None:
    if dirs and dirs[0] == "--model":
        model_level(dirs[1:])
        return
    rows: dict[str, list[dict[str, float]]] = {}
    for d in dirs:
        run = Path(d)
        cfg = OmegaConf.create(yaml.safe_load((run / ".hydra" / "config.yaml").read_text()))
        part = cfg.experiment.full_stack
        data = np.load(run / "trajectories.npz")
        stacks = sorted({k.split("/")[1] for k in data if k.startswith("full_stack/")})
        period = float(cfg.env.period_s)
        settle = int(round(float(part.settle_s) / period))
        for stack in stacks:
            series = {k.split("/")[-1]: data[k] for k in data if k.split("/")[1] == stack}
            n = len(series["time"])
            A_all, B_all = discrete_sequence(cfg.env, settle + n)
            integral = part.reference == "integral" and (
                part.get("exploration", "force") == "force" or stack.startswith("lqr")
            )
            out = floor(series, A_all[settle:], B_all[settle:], float(part.length_scale_m),
                        float(part.integral_gain), float(part.max_depth_m),
                        integral)  # fmt: skip
            rows.setdefault(stack, []).append(out)
    keys = ("excitation", "residual", "cond", "reach", "ident b", "contact")
    print("| stack | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    for stack, outs in rows.items():
        cells = []
        for key in keys:
            v = np.array([o[key] for o in outs])
            cells.append("–" if np.isnan(v).all() else f"{v.mean():.3g} ± {v.std():.2g}")
        print(f"| {stack} ({len(outs)} runs) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
