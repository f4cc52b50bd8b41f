"""Shared drawing helpers of the report's figures: colours, strided lines, axes finishing."""

from __future__ import annotations

import math
from collections.abc import Callable

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

MAX_POINTS = 20_000  # per line; longer series are strided for drawing only
_COLOURS = {"rbfnn": "tab:red", "prbfnn": "tab:blue", "critic": "tab:green", "lqr": "tab:red"}
_OTHER_COLOURS = ["tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
DESIRED = {"color": "black", "linestyle": "--", "linewidth": 1.2, "zorder": 3}
ORDER = ["rbfnn", "prbfnn", "critic", "lqr"]  # the paper's order (Fig. 8 before Fig. 9)

Controllers = dict[str, dict[str, np.ndarray]]  # controller -> short series name -> array


def colour(name: str, names: list[str]) -> str:
    if name in _COLOURS:
        return _COLOURS[name]
    others = [n for n in names if n not in _COLOURS]
    return _OTHER_COLOURS[others.index(name) % len(_OTHER_COLOURS)]


def stride(n: int) -> int:
    return max(1, math.ceil(n / MAX_POINTS))


def line(ax: Axes, t: np.ndarray, y: np.ndarray, **style: object) -> None:
    s = stride(len(t))
    ax.plot(t[::s], y[::s], **style)  # type: ignore[arg-type]


def having(ctrls: Controllers, *names: str) -> Controllers:
    return {c: s for c, s in ctrls.items() if all(n in s for n in names)}


def finish(ax: Axes, ylabel: str, title: str) -> None:
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    # one entry per label: a (T, 7) series (every joint of a seven-joint task) draws 7 lines
    handles, labels = ax.get_legend_handles_labels()
    first = dict(zip(labels, handles, strict=True))
    ax.legend(list(first.values()), list(first), fontsize=8, loc="best")


def single(draw: Callable[[Axes], None]) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(7.5, 3.8), layout="constrained")
    draw(ax)
    return fig


def per_controller(ctrls: Controllers, draw: Callable[[Axes, str], None]) -> plt.Figure:
    fig, axes = plt.subplots(
        len(ctrls), 1, figsize=(7.5, 3.2 * len(ctrls)), squeeze=False, layout="constrained"
    )
    for ax, c in zip(axes[:, 0], ctrls, strict=True):
        draw(ax, c)
    return fig
