"""PNG plots mirroring the paper's Figs. 6-16, drawn from one run's ``trajectories.npz``.

Each figure needs certain series (see ``admittance_bench.episode``); a figure whose series
are absent from every controller of a family is skipped. Families are the first part of a group
name (``tracking``, ``admittance``, ``full_stack``) and controllers the second; file names are
``<family>_figNN_<what>.png``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Literal

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from admittance_bench.episode import groups
from admittance_bench.report import figures_admittance as adm
from admittance_bench.report import figures_tracking as trk
from admittance_bench.report._plotting import ORDER, Controllers

FIGURES: dict[str, Callable[[Controllers], Figure | None]] = {
    "fig06_tracking": trk.fig06_tracking,
    "fig07_tracking_error": trk.fig07_tracking_error,
    "fig08-09_approximation": trk.fig08_09_approximation,
    "fig10_approximation_error": trk.fig10_approximation_error,
    "fig11-12_weights": trk.fig11_12_weights,
    "nodes": trk.nodes,
    "fig13_cartesian": adm.fig13_cartesian,
    "fig14_joint_space": adm.fig14_joint_space,
    "fig15_force": adm.fig15_force,
    "fig16_gain_norms": adm.fig16_gain_norms,
}
tested_joint = trk.tested_joint


def families(episode: Mapping[str, np.ndarray]) -> dict[str, Controllers]:
    """``{family: {controller: {series: array}}}`` from the ``family/controller/series`` names."""
    out: dict[str, Controllers] = {}
    for group in groups(episode):
        family, _, controller = group.partition("/")
        if not controller or "/" in controller:
            continue
        prefix = group + "/"
        ctrls = out.setdefault(family, {})
        ctrls[controller] = {
            name[len(prefix) :]: np.asarray(v)
            for name, v in episode.items()
            if name.startswith(prefix) and "/" not in name[len(prefix) :]
        }

    def rank(c: str) -> tuple[int, str]:
        return (ORDER.index(c) if c in ORDER else len(ORDER), c)

    return {f: {c: ctrls[c] for c in sorted(ctrls, key=rank)} for f, ctrls in out.items()}


def plot_episode(
    episode: Mapping[str, np.ndarray], out_dir: str | Path, title: str = ""
) -> list[Path]:
    """Write every figure whose series exist to ``out_dir``; return the PNG paths written."""
    return plot_seeds([episode], out_dir, title)


def plot_seeds(
    episodes: Sequence[Mapping[str, np.ndarray]], out_dir: str | Path, title: str = ""
) -> list[Path]:
    """Every figure of the first episode, each line drawn as the mean over ``episodes`` (the
    seeds of a group) with a shaded band from their minimum to their maximum.

    A line is averaged where every episode draws it over the same times; where they do not (a
    seed's run drew other lines or another time axis), the figure shows the first episode's
    lines and says so in its title."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    per_seed = [families(e) for e in episodes]
    for family, ctrls in per_seed[0].items():
        for name, make in FIGURES.items():
            fig = make(ctrls)
            if fig is None:
                continue
            others = [make(f[family]) if family in f else None for f in per_seed[1:]]
            note = _spread(fig, [o for o in others if o is not None], len(others))
            for other in others:
                if other is not None:
                    plt.close(other)
            heading = "; ".join(t for t in (title, note) if t)
            if heading:
                fig.suptitle(heading, fontsize=9)
            path = out / f"{family}_{name}.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
    return written


_STEPS: dict[str, Literal["pre", "post", "mid"]] = {
    "steps-post": "post", "steps-pre": "pre", "steps-mid": "mid", "steps": "pre"
}  # fmt: skip


def _spread(fig: Figure, others: list[Figure], n_others: int) -> str:
    """Replace each line of ``fig`` by the mean of it and the same line in ``others`` and shade
    their range; return what the figure shows."""
    if n_others == 0:
        return ""
    axes = fig.axes
    if len(others) < n_others or any(len(o.axes) != len(axes) for o in others):
        return "the first seed only (the seeds' figures differ)"
    for i, ax in enumerate(axes):
        if any(len(o.axes[i].lines) != len(ax.lines) for o in others):
            return "the first seed only (the seeds' figures differ)"
    for i, ax in enumerate(axes):
        for j, first in enumerate(ax.lines):
            x = np.asarray(first.get_xdata(), dtype=float)
            ys = [np.asarray(first.get_ydata(), dtype=float)]
            for o in others:
                other = o.axes[i].lines[j]
                if not np.array_equal(np.asarray(other.get_xdata(), dtype=float), x):
                    return "the first seed only (the seeds' time axes differ)"
                ys.append(np.asarray(other.get_ydata(), dtype=float))
            if any(y.shape != ys[0].shape for y in ys):
                return "the first seed only (the seeds' series differ in length)"
            stack = np.stack(ys)
            first.set_ydata(np.mean(stack, axis=0))
            lo, hi = np.min(stack, axis=0), np.max(stack, axis=0)
            if np.any(hi > lo):
                style = str(first.get_drawstyle())
                ax.fill_between(
                    x, lo, hi, color=first.get_color(), alpha=0.2, linewidth=0,
                    step=_STEPS.get(style),
                )  # fmt: skip
        ax.relim()
        ax.autoscale_view()
    return f"mean over {n_others + 1} seeds, shaded: min to max"
