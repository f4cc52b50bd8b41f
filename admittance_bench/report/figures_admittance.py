"""Figures of the outer-loop comparison, paper Sec. IV-B: Figs. 13-16."""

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
    single,
)


def _outer_line(ax: Axes, ctrls: Controllers, c: str, series: str, label: str) -> None:
    """One controller's series over time: the LQR solid, the others dotted, in its colour."""
    s = ctrls[c]
    style = {"linestyle": ":" if c != "lqr" else "-", "linewidth": 1.6}
    line(ax, s["time"], s[series], label=label, color=colour(c, list(ctrls)), **style)


def fig13_cartesian(ctrls: Controllers) -> Figure | None:
    """Fig. 13: x_d and the modified reference x_r in Cartesian space."""
    ctrls = having(ctrls, "time", "x_r")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        with_xd = having(ctrls, "x_d")
        if with_xd:
            first = next(iter(with_xd.values()))
            line(ax, first["time"], first["x_d"], label="x_d", **DESIRED)
        for c in ctrls:
            _outer_line(ax, ctrls, c, "x_r", f"x_r ({c})")
        finish(ax, "position [m]", "Fig. 13: desired and modified trajectory (Cartesian)")

    return single(draw)


def fig14_joint_space(ctrls: Controllers) -> Figure | None:
    """Fig. 14: the modified reference q_r in joint space (the joints that move)."""
    ctrls = having(ctrls, "time", "q_r")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        styles = ["-", ":", "--", "-."]
        for i, (c, s) in enumerate(ctrls.items()):
            q_r = s["q_r"].reshape(len(s["time"]), -1)
            for j in np.flatnonzero(np.ptp(q_r, axis=0) > 1e-9):
                line(
                    ax,
                    s["time"],
                    q_r[:, j],
                    label=f"q_r[{j}] ({c})",
                    linestyle=styles[i % len(styles)],
                    color=f"C{j}",
                )
        finish(ax, "joint angle [rad]", "Fig. 14: modified trajectory q_r (joint space)")

    return single(draw)


def fig15_force(ctrls: Controllers) -> Figure | None:
    """Fig. 15: interaction force, in N where the series has it (``force_N``, the full loop),
    else in the normalized units of eq. (76) (``force``, the model-level experiment)."""
    in_newtons = having(ctrls, "time", "force_N")
    series, unit = ("force_N", "force [N]") if in_newtons else ("force", "force [eq. (76) units]")
    ctrls = in_newtons or having(ctrls, "time", "force")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        for c in ctrls:
            _outer_line(ax, ctrls, c, series, c)
        finish(ax, unit, "Fig. 15: interaction force")

    return single(draw)


def fig16_gain_norms(ctrls: Controllers) -> Figure | None:
    """Fig. 16: ||iota|| of each controller and of the LQR gain of the same step."""
    ctrls = having(ctrls, "time", "gain")
    if not ctrls:
        return None

    def norm(g: np.ndarray) -> np.ndarray:
        return np.linalg.norm(g.reshape(len(g), -1), axis=1)

    def draw(ax: Axes) -> None:
        with_lqr = having(ctrls, "gain_lqr")
        if with_lqr:
            first = next(iter(with_lqr.values()))
            line(
                ax,
                first["time"],
                norm(first["gain_lqr"]),
                label="‖ι_lqr‖ (recursion (27))",
                **DESIRED,
            )
        for c, s in ctrls.items():
            line(ax, s["time"], norm(s["gain"]), label=f"‖ι‖ ({c})", color=colour(c, list(ctrls)))
        finish(ax, "gain norm", "Fig. 16: admittance gain norms")

    return single(draw)
