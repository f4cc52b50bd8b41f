"""The default layout of a recording: one tab per figure group of the paper, plus the 3D scene.

Tabs (each present only when its series exist; ``<g>`` is every group having the series):

- "3D scene": the Baxter, the surface and the force arrow (one view per robot when stacks carry
  their own body poses); beside it stiffness, damping, force.
- "Tracking (Figs. 6-7)": per group, q and q_d (or q_r) of the tested joint above the error.
- "Approximation (Figs. 8-10)": per group, F and F_hat; below, F - F_hat of every group.
- "Weights (Figs. 11-12)": per group, the recorded NN weights.
- "Nodes": the active node count of every group.
- "x_d, x_r (Figs. 13-14)": per group, x, x_d, x_r [m]; and q_r in joint space where recorded.
- "Force (Fig. 15)": the interaction force of every group.
- "Gains (Fig. 16)": the norms of the critic's and the LQR gain, and their components.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import rerun.blueprint as rrb

from admittance_bench.record.layout import (
    ROBOT_GROUP,
    column_labels,
    derived_series,
    entity_path,
    group_series,
    groups,
    pose_groups,
    robot_root,
)

# Where the 3D view looks from, at [m]: in front of the robot and to its right, at the right hand.
EYE_POSITION = (2.6, -2.0, 1.9)
EYE_TARGET = (0.5, -0.3, 1.0)


def _catalogue(episode: Mapping[str, np.ndarray]) -> dict[str, dict[str, int]]:
    """{group: {series name: number of columns (0 for 1-D)}}, derived series included."""
    out = {}
    for group in groups(episode):
        if group == ROBOT_GROUP:
            continue
        series = group_series(episode, group)
        series.update(derived_series(series))
        out[group] = {n: (v.shape[1] if v.ndim == 2 else 0) for n, v in series.items()}
    return out


def _ts(name: str, contents: list[str]) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(name=name, origin="/", contents=contents)


def _joint_entity(group: str, name: str, n_columns: int, joint: str) -> str:
    """Entity of column ``joint`` of a joint-space series, or all its columns if not labelled."""
    labels = column_labels(name, n_columns) if n_columns else ()
    return entity_path(group, name, joint) if joint in labels else entity_path(group, name) + "/**"


def _scene_views(
    episode: Mapping[str, np.ndarray], cat: dict[str, dict[str, int]]
) -> list[rrb.Spatial3DView]:
    """One 3D view of the whole world, or one per robot when groups carry poses of their own."""
    eye = rrb.EyeControls3D(position=EYE_POSITION, look_target=EYE_TARGET)
    robots = [g for g in pose_groups(episode) if g != ROBOT_GROUP]
    if not robots:
        return [rrb.Spatial3DView(name="Baxter", origin="/world", eye_controls=eye)]
    views = []
    shared = [g for g in cat if g not in robots]  # drawn on the robot of the `robot` group
    for group in ([ROBOT_GROUP] if ROBOT_GROUP in pose_groups(episode) else []) + robots:
        own = shared if group == ROBOT_GROUP else [group]
        contents = ["+ /world", f"+ {robot_root(group)}/**"] + [
            f"+ {entity_path('world', 'contact', g.replace('/', '_'))}/**" for g in own
        ]
        views.append(
            rrb.Spatial3DView(name=group, origin="/world", contents=contents, eye_controls=eye)
        )
    return views


def paper_blueprint(
    episode: Mapping[str, np.ndarray], *, tested_joint: str = "right_s1", scene: bool = True
) -> rrb.Blueprint:
    """The default blueprint for ``episode`` (module docstring); ``scene``: add the 3D tab."""
    cat = _catalogue(episode)

    def having(*names: str) -> list[str]:
        return [g for g, s in cat.items() if all(n in s for n in names)]

    tabs: list[rrb.Container] = []
    if scene:
        side = []
        for g in having("stiffness"):
            side.append(_ts(f"{g}: K, C", [entity_path(g, "stiffness"), entity_path(g, "damping")]))
        for g in having("force", "hand_pos"):
            side.append(_ts(f"{g}: force", [entity_path(g, "force")]))
        views = _scene_views(episode, cat)
        tabs.append(
            rrb.Horizontal(
                *views, rrb.Vertical(*side), column_shares=[3] * len(views) + [2], name="3D scene"
            )
            if side
            else rrb.Horizontal(*views, name="3D scene")
        )
    tracking = [
        rrb.Vertical(
            _ts(
                f"{g}: "
                + ", ".join(n for n in ("q", "q_d", "q_r") if n in cat[g])
                + f" [{tested_joint}]",
                [
                    _joint_entity(g, n, cat[g][n], tested_joint)
                    for n in ("q", "q_d", "q_r")
                    if n in cat[g]
                ],
            ),
            _ts(f"{g}: tracking error [rad]", [entity_path(g, "joint_error")]),
        )
        for g in having("joint_error")
    ]
    if tracking:
        tabs.append(rrb.Horizontal(*tracking, name="Tracking (Figs. 6-7)"))
    approx = having("F", "F_hat")
    if approx:
        per_group = [
            _ts(f"{g}: F, F_hat [N m]", [entity_path(g, "F"), entity_path(g, "F_hat")])
            for g in approx
        ]
        error = _ts(
            "approximation error F - F_hat [N m]", [entity_path(g, "approx_error") for g in approx]
        )
        tabs.append(
            rrb.Vertical(rrb.Horizontal(*per_group), error, name="Approximation (Figs. 8-10)")
        )
    weights = [_ts(f"{g}: weights", [entity_path(g, "weights") + "/**"]) for g in having("weights")]
    if weights:
        tabs.append(rrb.Horizontal(*weights, name="Weights (Figs. 11-12)"))
    if having("nodes"):
        tabs.append(
            rrb.Horizontal(
                _ts("active nodes", [entity_path(g, "nodes") for g in having("nodes")]),
                name="Nodes",
            )
        )
    cartesian = [
        _ts(
            f"{g}: x, x_d, x_r [m]", [entity_path(g, n) for n in ("x", "x_d", "x_r") if n in cat[g]]
        )
        for g in having("x_r")
    ]
    joint = [_ts(f"{g}: q_r [rad]", [entity_path(g, "q_r") + "/**"]) for g in having("q_r")]
    if cartesian or joint:
        rows = [rrb.Horizontal(*cartesian)] if cartesian else []
        rows += [rrb.Horizontal(*joint)] if joint else []
        tabs.append(rrb.Vertical(*rows, name="x_d, x_r (Figs. 13-14)"))
    if having("force"):
        tabs.append(
            rrb.Horizontal(
                _ts("force [N]", [entity_path(g, "force") for g in having("force")]),
                name="Force (Fig. 15)",
            )
        )
    gains = having("gain_norm")
    if gains:
        norms = [
            entity_path(g, n) for g in gains for n in ("gain_norm", "gain_lqr_norm") if n in cat[g]
        ]
        parts = [
            entity_path(g, n) + "/**" for g in gains for n in ("gain", "gain_lqr") if n in cat[g]
        ]
        tabs.append(
            rrb.Vertical(
                _ts("gain norms", norms), _ts("gain components", parts), name="Gains (Fig. 16)"
            )
        )
    return rrb.Blueprint(
        rrb.Tabs(*tabs), rrb.TimePanel(timeline="sim_time"), auto_views=False, auto_layout=False
    )
