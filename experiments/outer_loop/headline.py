"""Headline table of paper Sec. IV-B: how well the critic tracks the time-varying LQR gain.

Model-level environment x_{k+1} = A_e(k) x_k + B_e(k) f_k of eq. (76) at the paper's rate of
variation (0.05 rad/sample) and slower, S = R = 1, G = 0.98. For each controller, against the
time-varying LQR gain iota_lqr(k) of the same sample (recursion (27) from P(0) = 0):

    gain rel. error       |iota(k) - iota_lqr(k)| / |iota_lqr(k)|       mean over the window, final
    gain-norm rel. error  ||iota(k)| - |iota_lqr(k)|| / |iota_lqr(k)|   mean (the paper's Fig. 16)

mean +- std over seeds (independent exploration noise and x_d restarts), evaluation window
[eval_start, T) covering at least two periods of the variation. The cost column is the mean
stage cost (57) over the window, exploration noise included.
Run:  PYTHONPATH=. python experiments/outer_loop/headline.py
"""

from __future__ import annotations

import argparse
import inspect
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from model_loop import paper_env, rollout  # noqa: E402

from admittance_bench.control.admittance import augmented_system, augmented_weights  # noqa: E402
from admittance_bench.control.lqr import solve_dare  # noqa: E402
from admittance_bench.control.outer import (  # noqa: E402
    CriticController,
    FixedController,
    IdentifiedController,
    LQRController,
)

G, S, R = 0.98, 1.0, 1.0


def errors(gain: np.ndarray, ref: np.ndarray, ev: slice) -> dict[str, np.ndarray]:
    """Per-seed errors (B,); gain, ref (T, B, 1, 2)."""
    g, r = gain[ev, :, 0], ref[ev, :, 0]  # (Te, B, 2)
    nr = np.linalg.norm(r, axis=-1)
    rel = np.linalg.norm(g - r, axis=-1) / nr
    nrel = np.abs(np.linalg.norm(g, axis=-1) - nr) / nr
    return {"mean": rel.mean(0), "final": rel[-1], "norm_mean": nrel.mean(0)}


def cost(out: dict[str, np.ndarray], ev: slice) -> np.ndarray:
    """Per-seed mean of the stage cost (57) over the window (exploration included). (B,)"""
    chi, f = out["chi"][ev], out["f"][ev]  # (Te, B, 2), (Te, B, 1)
    return (S * (chi[..., 0] - chi[..., 1]) ** 2 + R * f[..., 0] ** 2).mean(0)


def pct(x: np.ndarray) -> str:
    return f"{100 * x.mean():.2f} ± {100 * x.std():.2f}"


def num(x: np.ndarray) -> str:
    return f"{x.mean():.3f} ± {x.std():.3f}"


def keyword_defaults(cls: type) -> dict:
    params = inspect.signature(cls.__init__).parameters.items()  # type: ignore[misc]
    return {k: v.default for k, v in params if v.kind == v.KEYWORD_ONLY}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--rates", type=float, nargs="+", default=[0.05, 0.01, 0.0025, 0.0005])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-start", type=int, default=1000)
    ap.add_argument("--min-eval", type=int, default=3000, help="fewest samples in the window")
    ap.add_argument("--restart-every", type=int, default=50)
    ap.add_argument("--forgetting", type=float, default=None, help="override the critic's beta")
    ap.add_argument("--noise-std", type=float, default=None, help="override the critic's noise")
    args = ap.parse_args()

    critic_kw: dict[str, float] = {}
    if args.forgetting is not None:
        critic_kw["forgetting"] = args.forgetting
    if args.noise_std is not None:
        critic_kw["noise_std"] = args.noise_std
    # The fixed admittance: the DARE gain of (76) at its mean damping c = 0.165 (sin = 0).
    A0, B0 = augmented_system(*paper_env(0.0)(0), G)
    fixed_gain, _ = solve_dare(A0[0], B0[0], *augmented_weights(S, R))

    print("critic knobs:", {**keyword_defaults(CriticController), **critic_kw})
    print(f"seeds: {args.seeds}, x_d restarted every {args.restart_every} samples, S=R=1, G={G}")
    print(
        "\n| rate [rad/sample] | T | controller | gain rel. err. mean [%]"
        " | gain rel. err. final [%] | gain-norm rel. err. mean [%] | safeguard acted"
        " | cost (57) per sample |"
    )
    print("|" + "---|" * 8)
    for rate in args.rates:
        T = args.eval_start + max(args.min_eval, int(np.ceil(2 * 2 * np.pi / rate)))
        ev = slice(args.eval_start, T)
        env = paper_env(rate)

        def run(ctrl, env=env, T=T):
            return rollout(ctrl, env, G, T, args.seeds, args.seed, args.restart_every)

        ref_out = run(LQRController(env, S, R, G))
        ref = ref_out["gain"]
        print(
            f"| {rate:g} | {T} | lqr (27): the reference | 0 | 0 | 0 | – "
            f"| {num(cost(ref_out, ev))} |"
        )
        ctrls = {
            "critic": CriticController(S, R, **critic_kw),
            "critic, RLS on targets as they come (retarget=False, window 10, beta 0.95)": (
                CriticController(S, R, retarget=False, target_window=10, forgetting=0.95)
            ),
            "identified": IdentifiedController(
                S, R, regressors="full", time_order=0, forgetting=0.75
            ),
            "lqr, frozen-time DARE": LQRController(env, S, R, G, mode="dare"),
            "fixed (DARE at c = 0.165)": FixedController(fixed_gain),
        }
        for name, ctrl in ctrls.items():
            out = run(ctrl)
            e = errors(out["gain"], ref, ev)
            acted = ctrl.diagnostics().get("safeguard_rejections")
            acted_s = "–" if acted is None else f"{np.mean(acted):.0f} / {T}"
            print(
                f"| {rate:g} | {T} | {name} | {pct(e['mean'])} | {pct(e['final'])} "
                f"| {pct(e['norm_mean'])} | {acted_s} | {num(cost(out, ev))} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
