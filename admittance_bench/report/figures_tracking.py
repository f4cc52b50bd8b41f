"""Figures of the inner-loop comparison, paper Sec. IV-A: Figs. 6-12 and the node count."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from admittance_bench.report._plotting import (
    DESIRED,
    Controllers,
    colour,
    finish,
    having,
    line,
    per_controller,
    single,
    stride,
)


def tested_joint(q_d: np.ndarray) -> int:
    """Column of q_d (T, n) that moves most: the tested joint (the others are held)."""
    return int(np.argmax(np.ptp(q_d, axis=0)))


def joint_series(series: np.ndarray, q_d: np.ndarray) -> np.ndarray:
    return series if series.ndim == 1 else series[:, tested_joint(q_d)]


def fig06_tracking(ctrls: Controllers) -> Figure | None:
    """Fig. 6: q of the tested joint vs q_d."""
    ctrls = having(ctrls, "time", "q", "q_d")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        first = next(iter(ctrls.values()))
        line(ax, first["time"], joint_series(first["q_d"], first["q_d"]), label="q_d", **DESIRED)
        for c, s in ctrls.items():
            line(
                ax,
                s["time"],
                joint_series(s["q"], s["q_d"]),
                label=f"q ({c})",
                color=colour(c, list(ctrls)),
            )
        finish(ax, "joint angle [rad]", "Fig. 6: tracking of the tested joint")

    return single(draw)


def fig07_tracking_error(ctrls: Controllers) -> Figure | None:
    """Fig. 7: tracking error q_d - q of the tested joint."""
    ctrls = {
        c: s
        for c, s in having(ctrls, "time").items()
        if "joint_error" in s or ("q" in s and "q_d" in s)
    }
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        for c, s in ctrls.items():
            e = (
                s["joint_error"]
                if "joint_error" in s
                else joint_series(s["q_d"] - s["q"], s["q_d"])
            )
            line(ax, s["time"], e, label=c, color=colour(c, list(ctrls)))
        finish(ax, "q_d − q [rad]", "Fig. 7: tracking error")

    return single(draw)


def fig08_09_approximation(ctrls: Controllers) -> Figure | None:
    """Figs. 8-9: F vs F_hat, one panel per controller."""
    ctrls = having(ctrls, "time", "F", "F_hat")
    if not ctrls:
        return None

    def draw(ax: Axes, c: str) -> None:
        s = ctrls[c]
        line(ax, s["time"], s["F"], label="F (true)", **DESIRED)
        line(ax, s["time"], s["F_hat"], label="F̂ (network)", color=colour(c, list(ctrls)))
        finish(ax, "[N m]", f"Figs. 8–9: estimation of F, {c}")

    return per_controller(ctrls, draw)


def fig10_approximation_error(ctrls: Controllers) -> Figure | None:
    """Fig. 10: approximation error F - F_hat."""
    ctrls = having(ctrls, "time", "F", "F_hat")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        for c, s in ctrls.items():
            line(ax, s["time"], s["F"] - s["F_hat"], label=c, color=colour(c, list(ctrls)))
        finish(ax, "F − F̂ [N m]", "Fig. 10: approximation error")

    return single(draw)


def fig11_12_weights(ctrls: Controllers) -> Figure | None:
    """Figs. 11-12: NN weights over time, one panel per controller."""
    ctrls = having(ctrls, "time", "weights")
    if not ctrls:
        return None

    def draw(ax: Axes, c: str) -> None:
        s = ctrls[c]
        w = s["weights"].reshape(len(s["time"]), -1)
        step = stride(len(s["time"]))
        ax.plot(s["time"][::step], w[::step], linewidth=0.8)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("Ŵ")
        ax.set_title(f"Figs. 11–12: NN weights ({w.shape[1]} shown), {c}", fontsize=10)
        ax.grid(True, alpha=0.3)

    return per_controller(ctrls, draw)


def nodes(ctrls: Controllers) -> Figure | None:
    """Active NN node count over time (Sec. IV-A: 256 -> 163 for the PRBFNN)."""
    ctrls = having(ctrls, "time", "nodes")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        for c, s in ctrls.items():
            ax.step(s["time"], s["nodes"], where="post", label=c, color=colour(c, list(ctrls)))
        finish(ax, "active nodes", "NN nodes over time")

    return single(draw)
