"""The plot panels of a recording as data: title, unit, lines, legend corner and axis range."""

# A ``Panel`` is one time-series view: at most ``MAX_LINES`` lines sharing one unit, the unit in
# brackets in its title (``"critic+prbfnn: force [N]"``). Lines that are the same series (e.g. the
# LQR's force as run and in its replay) are drawn once, named together (``"as run = greedy
# replay"``). Pure numpy: ``blueprint`` turns panels into Rerun views, ``recorder`` logs the marks.
#
# Legend: drawn in a corner of the plot that no sample of the lines falls in; where every corner
# holds some, the legend is hidden and the lines are named, with their colours, in the title.
#
# Axis range: where the panel has spikes (samples beyond the band of the middle 90 % of all its
# lines' samples by more than that band's width), its y range is that widened band, so that a
# spike, or one line's excursion, does not flatten the rest; each spike is drawn as a mark on the
# edge of that range at its time (``/marks/<series>/high`` above, ``/marks/<series>/low`` below).

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

MAX_LINES = 4  # lines per panel, spike marks not counted
MARKS = "/marks"  # root of the spike marks
BULK_PERCENTILES = (5.0, 95.0)  # the band of the bulk of a line's samples
SPIKE_MARGIN = 1.0  # beyond the band by more than its width: a spike (about 5 sigma)
LEGEND_MAX_COVERED = 0.0  # of the samples, at most, under the legend
CORNERS = ("LeftTop", "RightTop", "LeftBottom", "RightBottom")

# Colours by position in a panel (matplotlib's tab10), and their names for the titles.
PALETTE: tuple[tuple[str, tuple[int, int, int]], ...] = (
    ("blue", (31, 119, 180)),
    ("orange", (255, 127, 14)),
    ("green", (44, 160, 44)),
    ("grey", (127, 127, 127)),
    ("red", (214, 39, 40)),
    ("purple", (148, 103, 189)),
)

# The unit of every plotted series, by its short name ("1": a count or a pure number). The
# model level's force is in the paper's units, [N] at force scale 1; the full loop's ``force``
# is that force over ``env.force_scale`` and is not plotted (its ``force_N`` is).
UNITS: dict[str, str] = {
    **dict.fromkeys(
        ("x", "x_d", "x_r", "x_f", "greedy_x_r", "hand_pos", "path_ref", "surface_pos"), "m"
    ),  # fmt: skip
    **dict.fromkeys(
        (
            "force",
            "greedy_force",
            "oracle_force",
            "force_N",
            "greedy_force_N",
            "oracle_force_N",
            "force_measured_N",
            "force_target_N",
            "force_vec_N",
            "friction_vec_N",
            "force_measured_vec_N",
        ),
        "N",
    ),  # fmt: skip
    **dict.fromkeys(("q", "q_d", "q_r", "joint_error", "orientation_error_rad"), "rad"),
    **dict.fromkeys(("F", "F_hat", "approx_error"), "N m"),
    **dict.fromkeys(("gain", "gain_lqr", "gain_norm", "gain_lqr_norm"), "model units"),
    "stiffness": "N/m",
    "damping": "N s/m",
    "nodes": "1",
    "weights": "1",
    "surface_normal": "1",
    # the rate map's scores (record.rate_map): ratios
    **dict.fromkeys(("gain_rel_error_mean", "gain_rel_error_dare_mean", "cost_ratio"), "1"),
}


@dataclass(frozen=True)
class Line:
    """One plotted series: entity path, the series' short name (its unit's key), the label in
    the title, and its samples (for the axis range and the spike marks)."""

    entity: str
    series: str
    label: str
    values: np.ndarray  # (T,)
    time: np.ndarray  # (T,) [s]


@dataclass(frozen=True)
class Panel:
    """One time-series view (module docstring)."""

    what: str  # the title's first part; the unit follows in brackets
    lines: tuple[Line, ...]

    def __post_init__(self) -> None:
        merged: list[Line] = []
        for line in self.lines:
            same = next((m for m in merged if _same(m.values, line.values)), None)
            if same is None:
                merged.append(line)
            else:  # drawn once, named for both
                i = merged.index(same)
                merged[i] = Line(
                    same.entity, same.series, f"{same.label} = {line.label}", same.values,
                    same.time,
                )  # fmt: skip
        object.__setattr__(self, "lines", tuple(merged))

    @property
    def unit(self) -> str:
        return UNITS.get(self.lines[0].series, "?") if self.lines else "?"

    @property
    def title(self) -> str:
        return f"{self.what} [{self.unit}]"

    def colours(self) -> list[tuple[str, tuple[int, int, int]]]:
        return [PALETTE[i % len(PALETTE)] for i in range(len(self.lines))]

    def full_title(self) -> str:
        """The title, with the lines named in it when the legend is hidden."""
        if len(self.lines) == 1:  # named in the title if it is several series drawn once
            label = self.lines[0].label
            return f"{self.title}: {label}" if " = " in label else self.title
        if self.legend_corner() is not None:
            return self.title
        named = ", ".join(
            f"{line.label} ({name})"
            for line, (name, _) in zip(self.lines, self.colours(), strict=True)
        )
        return f"{self.title}: {named}"

    def y_range(self) -> tuple[float, float] | None:
        """The bulk of the panel's samples (all its lines pooled), or None (the viewer's own
        fit) where no sample is a spike."""
        band = bulk_band(np.concatenate([np.asarray(line.values, float) for line in self.lines]))
        if band is None or not band[2]:
            return None
        return band[0], band[1]

    def legend_corner(self) -> str | None:
        """The corner whose legend box covers fewest samples (``LEGEND_MAX_COVERED`` at most),
        or None (hide the legend). A single line needs no legend: its name is the title's."""
        if len(self.lines) < 2:
            return None
        y_range = self.y_range()
        entries = len(self.lines) + (  # the spike marks are legend entries too
            0 if y_range is None else sum(len(spike_marks(line, y_range)) for line in self.lines)
        )
        y = self.y_range() or _extent([line.values for line in self.lines])
        t = _extent([line.time for line in self.lines])
        if y is None or t is None:
            return None
        # a legend's box, as fractions of the plot (generous: a panel may be short)
        width, height = 0.35, min(0.9, 0.1 + 0.12 * entries)
        covered = dict.fromkeys(CORNERS, 0)
        total = 0
        for line in self.lines:
            u = (np.asarray(line.time, float) - t[0]) / max(t[1] - t[0], 1e-12)
            v = (np.asarray(line.values, float) - y[0]) / max(y[1] - y[0], 1e-12)
            ok = np.isfinite(v)
            u, v = u[ok], np.clip(v[ok], 0.0, 1.0)
            total += u.size
            left, right = u <= width, u >= 1.0 - width
            top, bottom = v >= 1.0 - height, v <= height
            covered["LeftTop"] += int((left & top).sum())
            covered["RightTop"] += int((right & top).sum())
            covered["LeftBottom"] += int((left & bottom).sum())
            covered["RightBottom"] += int((right & bottom).sum())
        best = min(CORNERS, key=lambda c: covered[c])
        return best if covered[best] <= LEGEND_MAX_COVERED * max(total, 1) else None


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two lines are the same series (to rounding: a replay of the run itself)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return False
    scale = float(np.nanmax(np.abs(a))) if a.size and np.isfinite(a).any() else 0.0
    return bool(np.allclose(a, b, rtol=1e-9, atol=1e-12 * scale, equal_nan=True))


def _extent(arrays: Sequence[np.ndarray]) -> tuple[float, float] | None:
    finite = [np.asarray(a, float)[np.isfinite(a)] for a in arrays]
    finite = [f for f in finite if f.size]
    if not finite:
        return None
    return float(min(f.min() for f in finite)), float(max(f.max() for f in finite))


def bulk_band(values: np.ndarray) -> tuple[float, float, bool] | None:
    """(lo, hi, has_spikes) of a line: its range if no sample is a spike, else the band of its
    bulk (``BULK_PERCENTILES``) widened by ``SPIKE_MARGIN`` of its width; None if no sample is
    finite."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    p_lo, p_hi = np.percentile(v, BULK_PERCENTILES)
    width = p_hi - p_lo
    if width <= 0.0:
        width = max(abs(p_hi), 1e-12)
    lo, hi = p_lo - SPIKE_MARGIN * width, p_hi + SPIKE_MARGIN * width
    if v.min() >= lo and v.max() <= hi:
        return float(v.min()), float(v.max()), False
    return float(lo), float(hi), True


def spike_marks(
    line: Line, y_range: tuple[float, float]
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{"high" or "low": (time [s], value on the edge)} of the samples outside ``y_range``."""
    v = np.asarray(line.values, dtype=np.float64)
    out = {}
    for side, mask, edge in (
        ("high", v > y_range[1], y_range[1]),
        ("low", v < y_range[0], y_range[0]),
    ):
        if mask.any():
            out[side] = (np.asarray(line.time)[mask], np.full(int(mask.sum()), edge))
    return out


def mark_entity(entity: str, side: str) -> str:
    """Where the spike marks of the line at ``entity`` are logged (``side``: high or low)."""
    return f"{MARKS}{entity}/{side}"


def panel(title: str, lines: Sequence[Line | None]) -> Panel | None:
    """A panel of the lines that exist (None: a series the episode lacks), or None if none do."""
    kept = tuple(line for line in lines if line is not None)
    return Panel(title, kept) if kept else None
