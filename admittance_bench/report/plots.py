"""PNG plots mirroring the paper's Figs. 6-16, drawn from one run's ``trajectories.npz``.

Each figure needs certain series (see ``admittance_bench.run.trajectory``); a figure whose series
are absent from every controller of a family is skipped. Families are the first part of a group
name (``tracking``, ``admittance``, ``full_stack``) and controllers the second; file names are
``<family>_figNN_<what>.png``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from admittance_bench.run.trajectory import groups  # noqa: E402

MAX_POINTS = 20_000  # per line; longer series are strided for drawing only
_COLOURS = {"rbfnn": "tab:red", "prbfnn": "tab:blue", "critic": "tab:green", "lqr": "tab:red"}
_OTHER_COLOURS = ["tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
_DESIRED = {"color": "black", "linestyle": "--", "linewidth": 1.2, "zorder": 3}
_ORDER = ["rbfnn", "prbfnn", "critic", "lqr"]  # the paper's order (Fig. 8 before Fig. 9)

Controllers = dict[str, dict[str, np.ndarray]]  # controller -> short series name -> array


def _colour(name: str, names: list[str]) -> str:
    if name in _COLOURS:
        return _COLOURS[name]
    others = [n for n in names if n not in _COLOURS]
    return _OTHER_COLOURS[others.index(name) % len(_OTHER_COLOURS)]


def _stride(n: int) -> int:
    return max(1, math.ceil(n / MAX_POINTS))


def _line(ax: Axes, t: np.ndarray, y: np.ndarray, **style: object) -> None:
    s = _stride(len(t))
    ax.plot(t[::s], y[::s], **style)  # type: ignore[arg-type]


def tested_joint(q_d: np.ndarray) -> int:
    """Column of q_d (T, n) that moves most: the tested joint (the others are held)."""
    return int(np.argmax(np.ptp(q_d, axis=0)))


def _joint(series: np.ndarray, q_d: np.ndarray) -> np.ndarray:
    return series if series.ndim == 1 else series[:, tested_joint(q_d)]


def _with(ctrls: Controllers, *names: str) -> Controllers:
    return {c: s for c, s in ctrls.items() if all(n in s for n in names)}


def _finish(ax: Axes, ylabel: str, title: str) -> None:
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def _single(draw: Callable[[Axes], None]) -> plt.Figure:
    fig, ax = plt.subplots(figsize=(7.5, 3.8), layout="constrained")
    draw(ax)
    return fig


def _per_controller(ctrls: Controllers, draw: Callable[[Axes, str], None]) -> plt.Figure:
    fig, axes = plt.subplots(
        len(ctrls), 1, figsize=(7.5, 3.2 * len(ctrls)), squeeze=False, layout="constrained"
    )
    for ax, c in zip(axes[:, 0], ctrls, strict=True):
        draw(ax, c)
    return fig


def fig06_tracking(ctrls: Controllers) -> plt.Figure | None:
    """Fig. 6: q of the tested joint vs q_d."""
    ctrls = _with(ctrls, "time", "q", "q_d")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        first = next(iter(ctrls.values()))
        _line(ax, first["time"], _joint(first["q_d"], first["q_d"]), label="q_d", **_DESIRED)
        for c, s in ctrls.items():
            _line(
                ax,
                s["time"],
                _joint(s["q"], s["q_d"]),
                label=f"q ({c})",
                color=_colour(c, list(ctrls)),
            )
        _finish(ax, "joint angle [rad]", "Fig. 6: tracking of the tested joint")

    return _single(draw)


def fig07_tracking_error(ctrls: Controllers) -> plt.Figure | None:
    """Fig. 7: tracking error q_d - q of the tested joint."""
    ctrls = {
        c: s
        for c, s in _with(ctrls, "time").items()
        if "joint_error" in s or ("q" in s and "q_d" in s)
    }
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        for c, s in ctrls.items():
            e = s["joint_error"] if "joint_error" in s else _joint(s["q_d"] - s["q"], s["q_d"])
            _line(ax, s["time"], e, label=c, color=_colour(c, list(ctrls)))
        _finish(ax, "q_d − q [rad]", "Fig. 7: tracking error")

    return _single(draw)


def fig08_09_approximation(ctrls: Controllers) -> plt.Figure | None:
    """Figs. 8-9: F vs F_hat, one panel per controller."""
    ctrls = _with(ctrls, "time", "F", "F_hat")
    if not ctrls:
        return None

    def draw(ax: Axes, c: str) -> None:
        s = ctrls[c]
        _line(ax, s["time"], s["F"], label="F (true)", **_DESIRED)
        _line(ax, s["time"], s["F_hat"], label="F̂ (network)", color=_colour(c, list(ctrls)))
        _finish(ax, "[N m]", f"Figs. 8–9: estimation of F, {c}")

    return _per_controller(ctrls, draw)


def fig10_approximation_error(ctrls: Controllers) -> plt.Figure | None:
    """Fig. 10: approximation error F - F_hat."""
    ctrls = _with(ctrls, "time", "F", "F_hat")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        for c, s in ctrls.items():
            _line(ax, s["time"], s["F"] - s["F_hat"], label=c, color=_colour(c, list(ctrls)))
        _finish(ax, "F − F̂ [N m]", "Fig. 10: approximation error")

    return _single(draw)


def fig11_12_weights(ctrls: Controllers) -> plt.Figure | None:
    """Figs. 11-12: NN weights over time, one panel per controller."""
    ctrls = _with(ctrls, "time", "weights")
    if not ctrls:
        return None

    def draw(ax: Axes, c: str) -> None:
        s = ctrls[c]
        w = s["weights"].reshape(len(s["time"]), -1)
        step = _stride(len(s["time"]))
        ax.plot(s["time"][::step], w[::step], linewidth=0.8)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("Ŵ")
        ax.set_title(f"Figs. 11–12: NN weights ({w.shape[1]} shown), {c}", fontsize=10)
        ax.grid(True, alpha=0.3)

    return _per_controller(ctrls, draw)


def nodes(ctrls: Controllers) -> plt.Figure | None:
    """Active NN node count over time (Sec. IV-A: 256 -> 163 for the PRBFNN)."""
    ctrls = _with(ctrls, "time", "nodes")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        for c, s in ctrls.items():
            ax.step(s["time"], s["nodes"], where="post", label=c, color=_colour(c, list(ctrls)))
        _finish(ax, "active nodes", "NN nodes over time")

    return _single(draw)


def fig13_cartesian(ctrls: Controllers) -> plt.Figure | None:
    """Fig. 13: x_d and the modified reference x_r in Cartesian space."""
    ctrls = _with(ctrls, "time", "x_r")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        with_xd = _with(ctrls, "x_d")
        if with_xd:
            first = next(iter(with_xd.values()))
            _line(ax, first["time"], first["x_d"], label="x_d", **_DESIRED)
        for c, s in ctrls.items():
            _line(
                ax,
                s["time"],
                s["x_r"],
                label=f"x_r ({c})",
                color=_colour(c, list(ctrls)),
                linestyle=":" if c != "lqr" else "-",
                linewidth=1.6,
            )
        _finish(ax, "position [m]", "Fig. 13: desired and modified trajectory (Cartesian)")

    return _single(draw)


def fig14_joint_space(ctrls: Controllers) -> plt.Figure | None:
    """Fig. 14: the modified reference q_r in joint space (the joints that move)."""
    ctrls = _with(ctrls, "time", "q_r")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        styles = ["-", ":", "--", "-."]
        for i, (c, s) in enumerate(ctrls.items()):
            q_r = s["q_r"].reshape(len(s["time"]), -1)
            for j in np.flatnonzero(np.ptp(q_r, axis=0) > 1e-9):
                _line(
                    ax,
                    s["time"],
                    q_r[:, j],
                    label=f"q_r[{j}] ({c})",
                    linestyle=styles[i % len(styles)],
                    color=f"C{j}",
                )
        _finish(ax, "joint angle [rad]", "Fig. 14: modified trajectory q_r (joint space)")

    return _single(draw)


def fig15_force(ctrls: Controllers) -> plt.Figure | None:
    """Fig. 15: interaction force."""
    ctrls = _with(ctrls, "time", "force")
    if not ctrls:
        return None

    def draw(ax: Axes) -> None:
        for c, s in ctrls.items():
            _line(
                ax,
                s["time"],
                s["force"],
                label=c,
                color=_colour(c, list(ctrls)),
                linestyle=":" if c != "lqr" else "-",
                linewidth=1.6,
            )
        _finish(ax, "force [N]", "Fig. 15: interaction force")

    return _single(draw)


def fig16_gain_norms(ctrls: Controllers) -> plt.Figure | None:
    """Fig. 16: ||iota|| of each controller and of the LQR gain of the same step."""
    ctrls = _with(ctrls, "time", "gain")
    if not ctrls:
        return None

    def norm(g: np.ndarray) -> np.ndarray:
        return np.linalg.norm(g.reshape(len(g), -1), axis=1)

    def draw(ax: Axes) -> None:
        with_lqr = _with(ctrls, "gain_lqr")
        if with_lqr:
            first = next(iter(with_lqr.values()))
            _line(
                ax,
                first["time"],
                norm(first["gain_lqr"]),
                label="‖ι_lqr‖ (recursion (27))",
                **_DESIRED,
            )
        for c, s in ctrls.items():
            _line(ax, s["time"], norm(s["gain"]), label=f"‖ι‖ ({c})", color=_colour(c, list(ctrls)))
        _finish(ax, "gain norm", "Fig. 16: admittance gain norms")

    return _single(draw)


FIGURES: dict[str, Callable[[Controllers], plt.Figure | None]] = {
    "fig06_tracking": fig06_tracking,
    "fig07_tracking_error": fig07_tracking_error,
    "fig08-09_approximation": fig08_09_approximation,
    "fig10_approximation_error": fig10_approximation_error,
    "fig11-12_weights": fig11_12_weights,
    "nodes": nodes,
    "fig13_cartesian": fig13_cartesian,
    "fig14_joint_space": fig14_joint_space,
    "fig15_force": fig15_force,
    "fig16_gain_norms": fig16_gain_norms,
}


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
        return (_ORDER.index(c) if c in _ORDER else len(_ORDER), c)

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
