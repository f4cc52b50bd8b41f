"""The layout a recording opens on: one per experiment, one tab per group of the paper's figures."""

# Every plot is a ``panels.Panel``: one unit (in brackets in its title), at most ``MAX_LINES``
# lines, named in a legend in the corner the data leaves free (else in the title, with their
# colours), and a y range that follows the bulk of the data where a spike would flatten it (the
# spike is marked on the range's edge). One panel per group (stack): the model level and the
# full loop, whose forces differ by orders of magnitude, never share a panel. Tabs (each present
# only when its series exist; ``<g>`` is each group having the series):
#
# - "3D scene": the robot of each stack (one 3D view per stack that carries its own body poses),
#   the surface coloured by stiffness, the force arrow; beside it each stack's force [N].
# - "Tracking (Figs. 6-7)": per group, q and q_d (or q_r) of the tested joint above the error.
# - "Approximation (Figs. 8-10)": per group, F and F_hat of the tested joint above F - F_hat.
# - "Weights (Figs. 11-12)": per group, up to four of the recorded NN weights.
# - "Nodes": the active node count of every group.
# - "x_d, x_r (Figs. 13-14)": per group, x, x_d, x_r [m] as run and x_r of the greedy replay.
# - "Force (Fig. 15)": per group, the force [N] as run, in the greedy replay (the learned gains
#   without exploration, what the metrics score) and in the LQR's replay (the oracle).
# - "Gains (Fig. 16)": per learner, its gain norm against the LQR's; below, the components.
# - "Contact force", "Friction", "Orientation" (``press3d``, ``wipe``): per stack, the normal force
#   against its target, the tangential friction, the hand's orientation error.
#
# ``LAYOUTS`` names the tabs of each experiment; ``blueprint(episode, experiment)`` builds them.

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from admittance_bench.record.layout import (
    ROBOT_GROUP,
    column_labels,
    entity_path,
    plotted_series,
    pose_groups,
    robot_of,
    robot_root,
)
from admittance_bench.record.panels import MAX_LINES, Line, Panel, mark_entity, spike_marks

# Where the 3D view looks from, at [m]: in front of the robot and to its right, at the right hand.
EYE_POSITION = (2.6, -2.0, 1.9)
EYE_TARGET = (0.5, -0.3, 1.0)

# How a series is named in a panel's title.
LABELS = {
    "force": "as run", "force_N": "as run", "greedy_force": "greedy replay",
    "greedy_force_N": "greedy replay", "oracle_force": "LQR replay",
    "oracle_force_N": "LQR replay", "force_target_N": "target", "force_measured_N": "measured",
    "greedy_x_r": "x_r greedy", "gain_norm": "learner", "gain_lqr_norm": "LQR",
}  # fmt: skip


@dataclass
class _Data:
    """The plotted series of an episode by group, and the tested joint."""

    series: dict[str, dict[str, np.ndarray]]
    time: dict[str, np.ndarray]
    joint: str
    # spike marks of the views built so far: {entity: (time [s], value on the range's edge)}
    marks: dict[str, tuple[np.ndarray, np.ndarray]]

    def has(self, *names: str) -> list[str]:
        return [g for g, s in self.series.items() if all(n in s for n in names)]

    def line(self, group: str, name: str, label: str | None = None) -> Line | None:
        """The series ``name`` of ``group`` (its tested joint's column if joint-space), or None."""
        values = self.series.get(group, {}).get(name)
        if values is None:
            return None
        entity = entity_path(group, name)
        if values.ndim == 2:
            labels = column_labels(name, values.shape[1])
            if self.joint not in labels:
                return None
            entity = entity_path(group, name, self.joint)
            values = values[:, labels.index(self.joint)]
        return Line(entity, name, label or LABELS.get(name, name), values, self.time[group])

    def columns(self, group: str, name: str, prefix: str = "") -> list[Line]:
        """Every column of a (T, n) series of ``group`` as a line."""
        values = self.series.get(group, {}).get(name)
        if values is None or values.ndim != 2:
            return []
        return [
            Line(
                entity_path(group, name, c),
                name,
                prefix + c,
                values[:, j],
                self.time[group],
            )
            for j, c in enumerate(column_labels(name, values.shape[1]))
        ]


def _data(episode: Mapping[str, np.ndarray], tested_joint: str) -> _Data:
    series, time = plotted_series(episode)
    return _Data(series, time, tested_joint, {})


def panel(what: str, lines: Sequence[Line | None]) -> Panel | None:
    """A panel of the lines that exist, or None if none do."""
    kept = tuple(line for line in lines if line is not None)
    return Panel(what, kept) if kept else None


def _chunks(what: str, lines: Sequence[Line | None]) -> list[Panel]:
    """Panels of at most MAX_LINES lines each."""
    kept = [line for line in lines if line is not None]
    return [Panel(what, tuple(kept[i : i + MAX_LINES])) for i in range(0, len(kept), MAX_LINES)]


def view(d: _Data, p: Panel) -> rrb.TimeSeriesView:
    """The Rerun view of a panel: its lines coloured and named, the legend in the corner the
    data leaves free (or hidden, the lines named in the title), the y range on the bulk of the
    data with the spike marks, if any."""
    y = p.y_range()
    corner = p.legend_corner()
    contents = [line.entity for line in p.lines]
    overrides: dict[Any, rrb.Visualizer] = {}
    for line, (_, rgb) in zip(p.lines, p.colours(), strict=True):
        overrides[line.entity] = rr.SeriesLines(colors=[rgb], names=[line.label]).visualizer()
        if y is None:
            continue
        for side, at in spike_marks(line, y).items():
            marks = mark_entity(line.entity, side)
            d.marks[marks] = at
            contents.append(marks)
            overrides[marks] = rr.SeriesPoints(
                colors=[rgb], names=["spike"],
                markers=["up" if side == "high" else "down"], marker_sizes=[5.0],
            ).visualizer()  # fmt: skip
    return rrb.TimeSeriesView(
        name=p.full_title(), origin="/", contents=contents, overrides=overrides,
        plot_legend=rrb.PlotLegend(visible=False)
        if corner is None
        else rrb.PlotLegend(corner=rrb.components.Corner2D.auto(corner), visible=True),
        axis_y=None if y is None else rrb.ScalarAxis(range=y, zoom_lock=False),
    )  # fmt: skip


def _grid(
    d: _Data, panels: Sequence[Panel | None], name: str | None = None
) -> rrb.Container | None:
    """Panels side by side (in rows of two beyond three), or None if there are none."""
    views: list[rrb.Container | rrb.View] = [view(d, p) for p in panels if p is not None]
    if not views:
        return None
    if len(views) <= 3:
        return rrb.Horizontal(*views, name=name)
    return rrb.Grid(*views, grid_columns=2, name=name)


# --- tabs -----------------------------------------------------------------------------------


def _forces(d: _Data, g: str) -> Panel | None:
    """Fig. 15 for one group: as run, greedy replay, LQR replay, target, in N."""
    as_run = "force_N" if "force_N" in d.series[g] else "force"
    names = (as_run, f"greedy_{as_run}", f"oracle_{as_run}", "force_target_N")
    return panel(f"{g}: force", [d.line(g, n) for n in names])


def _scene_views(episode: Mapping[str, np.ndarray], d: _Data) -> list[rrb.Spatial3DView]:
    """One 3D view of the whole world, or one per robot when stacks carry poses of their own."""
    eye = rrb.EyeControls3D(position=EYE_POSITION, look_target=EYE_TARGET)
    robots = pose_groups(episode)
    if not robots or robots == [ROBOT_GROUP]:
        return [rrb.Spatial3DView(name="Baxter", origin="/world", eye_controls=eye)]
    views = []
    for robot in robots:
        own = [g for g in d.series if robot_of(episode, g) == robot]
        contents = ["+ /world", f"+ {robot_root(robot)}/**"] + [
            f"+ {entity_path('world', kind, g.replace('/', '_'))}/**"
            for g in own
            for kind in ("contact", "surfaces", "path")
        ]
        name = robot[: -len("/robot")] if robot.endswith("/robot") else robot
        views.append(
            rrb.Spatial3DView(name=name, origin="/world", contents=contents, eye_controls=eye)
        )
    return views


def scene_tab(episode: Mapping[str, np.ndarray], d: _Data) -> rrb.Container:
    views = _scene_views(episode, d)
    side = [view(d, p) for g in d.has("hand_pos") if (p := _forces(d, g)) is not None]
    if not side:
        return rrb.Horizontal(*views, name="3D scene")
    return rrb.Horizontal(
        *views,
        rrb.Vertical(*side),
        column_shares=[3] * len(views) + [2 + len(views)],
        name="3D scene",
    )


def _side_by_side(items: Sequence[rrb.Container], name: str) -> rrb.Container | None:
    """Columns side by side, two per row beyond two."""
    if not items:
        return None
    if len(items) <= 2:
        return rrb.Horizontal(*items, name=name)
    return rrb.Grid(*items, grid_columns=2, name=name)


def tracking_tab(d: _Data) -> rrb.Container | None:
    columns = []
    for g in d.has("joint_error"):
        refs = [d.line(g, n) for n in ("q", "q_d", "q_r")]
        ref = panel(f"{g}: joint {d.joint}", refs)
        err = panel(f"{g}: tracking error q_d - q, {d.joint}", [d.line(g, "joint_error")])
        columns.append(rrb.Vertical(*[view(d, p) for p in (ref, err) if p is not None]))
    return _side_by_side(columns, "Tracking (Figs. 6-7)")


def approximation_tab(d: _Data) -> rrb.Container | None:
    groups = d.has("F", "F_hat")
    if not groups:
        return None
    per_group = _grid(
        d, [panel(f"{g}: F, F_hat", [d.line(g, "F"), d.line(g, "F_hat")]) for g in groups]
    )
    errors = _grid(d, _chunks("F - F_hat", [d.line(g, "approx_error", g) for g in groups]))
    rows = [c for c in (per_group, errors) if c is not None]
    return rrb.Vertical(*rows, name="Approximation (Figs. 8-10)")


def weights_tab(d: _Data) -> rrb.Container | None:
    panels = [
        panel(f"{g}: weights", d.columns(g, "weights", "w")[:MAX_LINES]) for g in d.has("weights")
    ]
    return _grid(d, panels, "Weights (Figs. 11-12)")


def nodes_tab(d: _Data) -> rrb.Container | None:
    return _grid(
        d, _chunks("active nodes", [d.line(g, "nodes", g) for g in d.has("nodes")]), "Nodes"
    )


def reference_tab(d: _Data) -> rrb.Container | None:
    panels = [
        panel(f"{g}: x, x_d, x_r", [d.line(g, n) for n in ("x", "x_d", "x_r", "greedy_x_r")])
        for g in d.has("x_r")
    ]
    return _rows_by_part(d, panels, "x_d, x_r (Figs. 13-14)")


def force_tab(d: _Data) -> rrb.Container | None:
    groups = sorted(set(d.has("force") + d.has("force_N")))
    panels = [_forces(d, g) for g in groups]
    return _rows_by_part(d, panels, "Force (Fig. 15)")


def _rows_by_part(d: _Data, panels: Sequence[Panel | None], name: str) -> rrb.Container | None:
    """One row per part (the first component of the group: admittance, full_stack, ...)."""
    kept = [p for p in panels if p is not None]
    if not kept:
        return None
    parts: dict[str, list[Panel]] = {}
    for p in kept:
        parts.setdefault(p.what.split("/", 1)[0], []).append(p)
    if len(parts) == 1:
        return rrb.Horizontal(*[view(d, p) for p in kept], name=name)
    rows = [rrb.Horizontal(*[view(d, p) for p in ps]) for ps in parts.values()]
    return rrb.Vertical(*rows, name=name)


def _learners(d: _Data) -> list[str]:
    """Groups whose gain is not the LQR gain itself (every group with gains if none is)."""
    groups = d.has("gain", "gain_lqr")
    learners = [
        g
        for g in groups
        if d.series[g]["gain"].shape != d.series[g]["gain_lqr"].shape
        or not np.allclose(d.series[g]["gain"], d.series[g]["gain_lqr"], equal_nan=True)
    ]
    return learners or groups


def gains_tab(d: _Data) -> rrb.Container | None:
    columns = []
    for g in _learners(d):
        norms = panel(f"{g}: gain norm", [d.line(g, "gain_norm"), d.line(g, "gain_lqr_norm")])
        parts = panel(f"{g}: gains", d.columns(g, "gain") + d.columns(g, "gain_lqr", "LQR "))
        columns.append(rrb.Vertical(*[view(d, p) for p in (norms, parts) if p is not None]))
    return _side_by_side(columns, "Gains (Fig. 16)")


def contact_tab(d: _Data) -> rrb.Container | None:
    groups = d.has("force_target_N")
    return _grid(d, [_forces(d, g) for g in groups], "Contact force")


def friction_tab(d: _Data) -> rrb.Container | None:
    groups = d.has("friction_vec_N")
    return _grid(
        d,
        [panel(f"{g}: friction on the hand", d.columns(g, "friction_vec_N")) for g in groups],
        "Friction",
    )


def orientation_tab(d: _Data) -> rrb.Container | None:
    groups = d.has("orientation_error_rad")
    return _grid(
        d,
        [panel(f"{g}: orientation error", [d.line(g, "orientation_error_rad")]) for g in groups],
        "Orientation",
    )


Tab = Callable[[_Data], "rrb.Container | None"]
PAPER_TABS: tuple[Tab, ...] = (
    tracking_tab, approximation_tab, weights_tab, nodes_tab, reference_tab, force_tab, gains_tab,
)  # fmt: skip
# experiment -> its tabs after the 3D scene (the scene comes first when the model is given)
LAYOUTS: dict[str, tuple[Tab, ...]] = {
    "tracking": (tracking_tab, approximation_tab, weights_tab, nodes_tab),
    "admittance": (force_tab, reference_tab, gains_tab),
    "full_stack": (force_tab, reference_tab, gains_tab, tracking_tab, approximation_tab, nodes_tab),
    "paper": PAPER_TABS,
    "press3d": (contact_tab, reference_tab, gains_tab, orientation_tab, tracking_tab),
    "wipe": (contact_tab, friction_tab, orientation_tab, reference_tab, gains_tab, tracking_tab),
}
# experiments that write no episode recording: rate_map has its own (record.rate_map), the
# benchmark records nothing, and train_rl's learning curve is its learning_curve.png
OWN_RECORDING = ("rate_map", "benchmark", "train_rl")


def build(
    episode: Mapping[str, np.ndarray], experiment: str | None = None, *,
    tested_joint: str = "right_s1", scene: bool = True,
) -> tuple[rrb.Blueprint, dict[str, tuple[np.ndarray, np.ndarray]]]:  # fmt: skip
    """The layout of ``experiment`` (``LAYOUTS``; None or another name: every paper tab) for
    ``episode`` (``scene``: the 3D tab first), and the spike marks its views show
    ({entity: (time [s], value)}), which the recorder logs."""
    d = _data(episode, tested_joint)
    tabs: list[rrb.Container] = [scene_tab(episode, d)] if scene else []
    for tab in LAYOUTS.get(experiment or "", PAPER_TABS):
        built = tab(d)
        if built is not None:
            tabs.append(built)
    layout = rrb.Blueprint(
        rrb.Tabs(*tabs), rrb.TimePanel(timeline="sim_time"), auto_views=False, auto_layout=False
    )
    return layout, d.marks


def blueprint(
    episode: Mapping[str, np.ndarray], experiment: str | None = None, *,
    tested_joint: str = "right_s1", scene: bool = True,
) -> rrb.Blueprint:  # fmt: skip
    """The layout of ``experiment`` for ``episode`` (``build``)."""
    return build(episode, experiment, tested_joint=tested_joint, scene=scene)[0]
