"""PNG plots mirroring the paper's Figs. 6-16, drawn from one run's ``trajectories.npz``.

Each figure needs certain series (see ``admittance_bench.episode``); a figure whose series
are absent from every controller of a family is skipped. Families are the first part of a group
name (``tracking``, ``admittance``, ``full_stack``) and controllers the second; file names are
``<family>_figNN_<what>.png``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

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
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for family, ctrls in families(episode).items():
        for name, make in FIGURES.items():
            fig = make(ctrls)
            if fig is None:
                continue
            if title:
                fig.suptitle(title, fontsize=9)
            path = out / f"{family}_{name}.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
    return written
