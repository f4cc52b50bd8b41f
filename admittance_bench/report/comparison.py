"""One run's tables: the paper's two comparisons beside its numbers, and each MuJoCo loop's own.

``comparison_tables(metrics)`` is what ``admittance-bench`` prints and writes as ``table.md``. The
report calls it with group means ± std (values given as :class:`Summary`) instead of one run's.
Each table is titled with its task, environment profile and sensor; the paper's numbers and its
claims (``report.claims``, each with a verdict) appear where the run is the paper's experiment.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from admittance_bench.config.parts import PARTS
from admittance_bench.report import paper_values as paper
from admittance_bench.report.aggregate import Summary
from admittance_bench.report.claims import ADMITTANCE_CLAIMS, TRACKING_CLAIMS, Claim
from admittance_bench.report.runs import controller_view
from admittance_bench.report.tasks import as_run_vs_lqr, display

# (metrics key, row title, where the paper shows it)
_TRACKING_ROWS = [
    ("max_abs_error_rad", "tracking error bound, max abs(q_d − q) [rad]", "Figs. 6–7"),
    ("rms_error_rad", "tracking error, RMS [rad]", "—"),
    ("approx_error_mean", "approximation error F − F̂, mean [N m]", "Fig. 10"),
    ("approx_error_at_max_abs", "approximation error, largest (signed) [N m]", "Fig. 10"),
    ("approx_error_time_at_max_abs_s", "time of the largest approximation error [s]", "Fig. 10"),
    ("nodes_final", "NN nodes, final", "Sec. IV-A"),
    ("nodes_pruned", "NN nodes pruned", "Sec. IV-A"),
    ("nodes_added", "NN nodes added", "Sec. IV-A, Fig. 12"),
    ("controller_us_per_step", "controller time per step [µs]", "—"),
]
# Sec. IV-B: what answers "does the critic learn the LQR's policy?" first, then the episode as run
_ADMITTANCE_ROWS = [
    ("gain_rel_error_mean", "gain error ‖ι − ι_lqr‖/‖ι_lqr‖ against (27), mean", "Fig. 16"),
    ("gain_rel_error_final", "gain error against (27), final", "Fig. 16"),
    ("gain_sign_agreement", "gain sign agreement with (27), fraction of the window", "Fig. 16"),
    ("cost_ratio", "greedy cost ratio: learned gains replayed without exploration / oracle LQR's",
     "—"),
    ("greedy_force_final_abs_N", "final force abs(f), greedy replay [N]", "Fig. 15"),
    ("force_final_abs_N", "final force abs(f), as run (with exploration) [N]", "Fig. 15"),
    ("gain_norm_rel_error_mean", "gain norm error abs(‖ι‖ − ‖ι_lqr‖)/‖ι_lqr‖, mean", "Fig. 16"),
    ("gain_final", "gain ι, final", "Fig. 16"),
    ("force_rms_N", "force RMS, as run (with exploration) [N]", "Fig. 15"),
    ("force_peak_abs_N", "force peak abs, as run (with exploration) [N]", "Fig. 15"),
    ("cost", "cost (57) Σ χᵀS̄χ + fᵀRf, as run (with exploration)", "—"),
    ("cost_as_run_vs_lqr", "cost (57) as run / LQR's in the same run", "—"),
]  # fmt: skip
_TRACKING_ORDER = ["rbfnn", "prbfnn"]
_ADMITTANCE_ORDER = ["critic", "lqr"]
_NAMES = {"rbfnn": "RBFNN", "prbfnn": "PRBFNN", "critic": "critic", "lqr": "LQR"}
# a heading names the controllers its table compares, the proposed one first
_TITLE_NAMES = {
    "prbfnn": "PRBFNN",
    "rbfnn": "conventional RBFNN",
    "critic": "critic learning",
    "lqr": "LQR",
}


def _versus(block: Mapping[str, Any], baseline: str) -> str:
    """``A vs B``: the controllers of a block, the baseline last (``critic learning vs LQR``)."""
    names = [c for c in block if c != baseline] + [c for c in block if c == baseline]
    return " vs ".join(_TITLE_NAMES.get(c, c) for c in names)


def format_value(value: Any) -> str:
    """A number to 4 significant digits; a Summary as ``mean ± std``; a list as ``[a, b]``."""
    if value is None:
        return "n/a"
    if isinstance(value, Summary):
        if math.isnan(value.std):
            return format_value(value.mean)
        if value.same_every_seed:
            return f"{format_value(value.mean)} (same for every seed)"
        return f"{format_value(value.mean)} ± {value.std:.2g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    if isinstance(value, int):
        return str(value)
    return f"{value:.4g}"


def _ordered(names: list[str], preferred: list[str]) -> list[str]:
    return [n for n in preferred if n in names] + [n for n in names if n not in preferred]


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return [_row(header), _row(["---"] * len(header)), *(_row(r) for r in rows)]


def _tracking_table(block: Mapping[str, Mapping[str, Any]], paper_columns: bool) -> list[str]:
    controllers = _ordered(list(block), _TRACKING_ORDER)
    header = ["quantity", "paper figure"] if paper_columns else ["quantity"]
    for c in controllers:
        name = _NAMES.get(c, c)
        with_paper = paper_columns and c in paper.TRACKING
        header += [f"{name} (paper)", f"{name} (ours)"] if with_paper else [f"{name} (ours)"]
    rows = []
    for key, title, where in _TRACKING_ROWS:
        cells = [title, where] if paper_columns else [title]
        for c in controllers:
            if paper_columns and c in paper.TRACKING:
                reported = paper.TRACKING[c].get(key)
                if key == "approx_error_time_at_max_abs_s":
                    reported = paper.APPROX_ERROR_PEAK_TIME_S
                cells.append(reported.text() if reported else paper.NOT_REPORTED)
            cells.append(format_value(block[c].get(key)))
        rows.append(cells)
    return _table(header, rows)


def _admittance_table(block: Mapping[str, Mapping[str, Any]], paper_columns: bool) -> list[str]:
    controllers = _ordered(list(block), _ADMITTANCE_ORDER)
    ratios = as_run_vs_lqr(block)
    header = ["quantity", "paper figure", "paper"] if paper_columns else ["quantity"]
    header += [f"{_NAMES.get(c, c)} (ours)" for c in controllers]
    rows = []
    for key, title, where in _ADMITTANCE_ROWS:
        cells = [title, where, paper.NOT_REPORTED] if paper_columns else [title]
        for c in controllers:
            value = ratios.get(c) if key == "cost_as_run_vs_lqr" else block[c].get(key)
            reference = value is None and block[c].get("controller", c) == "lqr"
            cells.append("— (reference)" if reference and "gain" in key else format_value(value))
        rows.append(cells)
    return _table(header, rows)


def _claims_table(claims: tuple[Claim, ...], blocks: Mapping[str, Any]) -> list[str]:
    """One verdict row per claim: the number it rests on, the threshold, the verdict."""
    return _table(["paper", "claim", "ours", "threshold", "verdict"], claims_rows(claims, blocks))


def claims_rows(claims: tuple[Claim, ...], blocks: Mapping[str, Any]) -> list[list[str]]:
    """The cells of the claims table: paper, claim, ours, threshold, verdict."""
    rows = []
    for claim in claims:
        value, verdict = claim.verdict(blocks)
        threshold = "—" if claim.threshold is None else f"{claim.relation} {claim.threshold:g}"
        number = "—" if value is None else f"{format_value(value)} ({claim.quantity})"
        rows.append([claim.figure, claim.text, number, threshold, f"**{verdict}**"])
    return rows


def by_name(block: Mapping[str, Any]) -> dict[str, Mapping[str, Any]]:
    """Controller blocks by controller name, for the paper's claims (which name them)."""
    out: dict[str, Mapping[str, Any]] = {}
    for label, values in block.items():
        if isinstance(values, Mapping):
            out.setdefault(str(values.get("controller", label)), values)
    return out


def _node(config: Any, key: str) -> Mapping[str, Any]:
    """``config[key]`` where it is a mapping, else empty (a config may hold a name instead)."""
    node = config.get(key) if isinstance(config, Mapping) else None
    return node if isinstance(node, Mapping) else {}


def _plain(value: Any) -> Any:
    """A config value; a group's mean where the report gives one."""
    return value.mean if isinstance(value, Summary) else value


def _setting(config: Mapping[str, Any] | None, loop: str) -> str:
    """What the run ran in: the environment profile (with env.rate when not 1) and the sensor."""
    if not config:
        return ""
    env, sensor = _node(config, "env"), _node(config, "sensor")
    parts = []
    surface = _node(_node(config, "experiment"), loop).get("surface")
    if loop in PARTS and PARTS[loop].scene == "task" and isinstance(surface, str):
        parts.append(f"surface={surface}")
    if loop != "tracking" and env.get("name") is not None:
        name = str(env["name"])
        parts.append(f"env={name}" + (" (eq. (76))" if name == "paper" else ""))
        if env.get("rate") is not None and float(_plain(env["rate"])) != 1.0:
            parts.append(f"env.rate={float(_plain(env['rate'])):g}")
    if sensor.get("name") is not None:
        parts.append(f"sensor={sensor['name']}")
    return ", ".join(parts)


def _paper_setting(config: Mapping[str, Any] | None, loop: str) -> bool:
    """Whether the run is the paper's experiment (else its numbers and claims are not shown):
    the ideal sensor, and for Sec. IV-B eq. (76) at its own rate with S = R = 1, G = 0.98."""
    if not config:
        return True  # a report's group means: the config is in the report's groups table
    sensor = _node(config, "sensor").get("name", "ideal")
    if loop == "tracking":
        part = _node(_node(config, "experiment"), "tracking")
        signal = (part.get("amplitude_rad", 1.0), part.get("time_scale_s", 10.0))
        return sensor == "ideal" and tuple(float(_plain(v)) for v in signal) == (1.0, 10.0)
    env, cost = _node(config, "env"), _node(config, "admittance")
    return (
        sensor == "ideal"
        and env.get("name", "paper") == "paper"
        and float(_plain(env.get("rate", 1.0))) == 1.0
        and tuple(float(_plain(cost.get(k, v))) for k, v in (("S", 1), ("R", 1), ("G", 0.98)))
        == (1.0, 1.0, 0.98)
    )


def _titled(title: str, setting: str) -> str:
    return f"{title} — {setting}" if setting else title


# the rows of a MuJoCo loop's table: (block, key, title)
_STACK_ROWS = [
    ("task", "normal_force_error_rms_N", "normal force error against f*, RMS [N]"),
    ("task", "path_error_rms_m", "path error along the surface, RMS [m]"),
    ("task", "contact_loss_fraction", "contact lost, fraction of the window"),
    ("task", "force_mean_N", "normal force, mean [N]"),
    ("outer", "gain_rel_error_mean", "gain error ‖ι − ι_lqr‖/‖ι_lqr‖ against (27), mean"),
    ("outer", "gain_sign_agreement", "gain sign agreement with (27), fraction of the window"),
    ("outer", "model_replay", "the gains replayed on model (4)"),
    ("outer", "model_replay_cost_ratio", "model (4) replay cost / oracle LQR's"),
    ("outer", "force_final_abs_N", "final force abs(f), as run [N]"),
    ("outer", "force_rms_N", "force RMS, as run (with exploration) [N]"),
    ("outer", "force_peak_abs_N", "force peak abs, as run (with exploration) [N]"),
    ("outer", "cost", "cost (57), as run (with exploration)"),
    ("outer", "cost_as_run_vs_lqr", "cost (57) as run / LQR's in the same run"),
    ("inner", "max_abs_error_rad", "tracking error, max abs(q_r − q) [rad]"),
    ("inner", "rms_error_rad", "tracking error, RMS [rad]"),
    ("inner", "nodes_final", "NN nodes, final"),
    ("inner", "controller_us_per_step", "inner controller time per step [µs]"),
]
_TASK_TITLES = {
    "full_stack": "Fig. 1: the full loop in MuJoCo (contact plugin, outer loop, CLIK, inner loop)",
    "press3d": "press3d: the hand presses a compliant surface with all seven joints (MuJoCo)",
    "wipe": "wipe: the hand wipes a compliant surface along a path (MuJoCo)",
}


def _stack_table(block: Mapping[str, Any]) -> tuple[str, list[str]]:
    """(the stacks compared, the table) of a MuJoCo loop's block: one column per stack."""
    outer = {k: v for k, v in (block.get("admittance") or {}).items() if isinstance(v, Mapping)}
    inner = {k: v for k, v in (block.get("tracking") or {}).items() if isinstance(v, Mapping)}
    task = {k: v for k, v in (block.get("task") or {}).items() if isinstance(v, Mapping)}
    stacks = []  # (title, outer label, inner label), the proposed stack first
    for role in ("proposed", "baseline", None):
        o = [k for k, v in outer.items() if v.get("role") == role]
        i = [k for k, v in inner.items() if v.get("role") == role]
        stacks += [(f"{a}+{b}", a, b) for a, b in zip(o, i, strict=False)]
    ratios = as_run_vs_lqr(outer)
    parts = {"outer": outer, "inner": inner}
    rows = []
    for loop, key, title in _STACK_ROWS:
        cells = []
        for name, o, i in stacks:
            if loop == "task":
                value = task.get(name, {}).get(key)
            elif key == "cost_as_run_vs_lqr":
                value = ratios.get(o)
            else:
                value = parts[loop][o if loop == "outer" else i].get(key)
            cells.append(format_value(value))
        if any(c != "n/a" for c in cells):
            rows.append([title, *cells])
    header = ["quantity", *(display(name) for name, _, _ in stacks)]
    return " vs ".join(display(name) for name, _, _ in stacks), _table(header, rows)


def comparison_tables(
    metrics: Mapping[str, Any], heading_level: int = 3, config: Mapping[str, Any] | None = None,
    run_label: str = "",
) -> str:  # fmt: skip
    """Markdown: one run's tables, each titled with its task, environment and sensor.

    Args:
        metrics: a ``metrics.json`` dict (either layout, ``runs.controller_view``); values may
            also be :class:`Summary` (mean ± std over seeds). Blocks that are absent are skipped.
        heading_level: Markdown level of the section headings (3: ``###``).
        config: the run's config, if not the one ``metrics`` records (``metrics["config"]``;
            a report's group means give their first run's, whose strings the means lack).
        run_label: what tells this run apart from the others of its sweep (``env=slow``), put
            in the status line after the experiment.

    Returns:
        Markdown text: a status line, then per part its table once: Sec. IV-A (``tracking``) and
        Sec. IV-B (``admittance`` on model (4)) beside the paper's numbers, each followed by a
        verdict per claim of the paper, where the run is the paper's experiment; each MuJoCo
        loop (``full_stack``, ``press3d``, ``wipe``) as one table of its stacks.
    """
    label = f"  {run_label}" if run_label else ""
    metrics = controller_view(metrics, config)
    recorded = metrics.get("config")
    cfg = config if config is not None else recorded if isinstance(recorded, Mapping) else None
    lines = [
        f"experiment={metrics.get('experiment', '?')}{label}  seed={metrics.get('seed', '?')}  "
        f"status={metrics.get('status', '?')}"
    ]
    if metrics.get("status", "ok") != "ok" and metrics.get("reason"):
        lines[0] += f"  reason: {metrics['reason']}"
    hashes = "#" * heading_level
    experiment = metrics.get("experiment")
    mujoco = experiment in _TASK_TITLES  # its top-level blocks copy its task's: not repeated
    tracking = metrics.get("tracking")
    if isinstance(tracking, Mapping) and tracking and not mujoco:
        start = next(iter(tracking.values())).get("eval_start_s")
        as_paper = _paper_setting(cfg, "tracking")
        part = _node(_node(cfg, "experiment"), "tracking")
        amplitude = float(_plain(part.get("amplitude_rad", 1.0)))
        signal = (
            f"q_d = {'' if amplitude == 1.0 else f'{amplitude:g} '}sin(t/"
            f"{float(_plain(part.get('time_scale_s', 10.0))):g})"
        )
        title = (
            f"Sec. IV-A: inner loop in MuJoCo, {_versus(tracking, 'rbfnn')}, joint "
            f"{str(part.get('joint', 'right_s1')).replace('right_', '')} tracks {signal}"
        )
        lines += ["", f"{hashes} {_titled(title, _setting(cfg, 'tracking'))}", ""]
        lines += _tracking_table(tracking, as_paper)
        lines += [
            "",
            f"Errors over the evaluation window [{format_value(start)} s, end]"
            + ("; the paper does not state its window." if as_paper else "."),
        ]
        if as_paper:
            lines += ["", "The paper's claims (Sec. IV-A):", ""]
            lines += _claims_table(TRACKING_CLAIMS, by_name(tracking))
    admittance = metrics.get("admittance")
    if isinstance(admittance, Mapping) and admittance and not mujoco:
        as_paper = _paper_setting(cfg, "admittance")
        title = f"Sec. IV-B: outer loop on model (4), {_versus(admittance, 'lqr')}"
        lines += ["", f"{hashes} {_titled(title, _setting(cfg, 'admittance'))}", ""]
        lines += _admittance_table(admittance, as_paper)
        lines += [
            "",
            "As run: the episode with the learner's exploration; greedy: the learned gains "
            "replayed without it on the same environment and x_d.",
        ]
        if as_paper:
            lines += [
                "",
                "The paper gives no numbers for Sec. IV-B, only these claims (S = R = 1):",
            ]
            lines += [""] + _claims_table(ADMITTANCE_CLAIMS, by_name(admittance))
    for name, title in _TASK_TITLES.items():
        block = metrics.get(name)
        if isinstance(block, Mapping) and (block.get("admittance") or block.get("tracking")):
            versus, table = _stack_table(block)
            heading = _titled(f"{title}, {versus}", _setting(cfg, name))
            lines += ["", f"{hashes} {heading}", "", *table]
    if len(lines) == 1:
        lines += ["", "(no tracking or admittance block in these metrics)"]
    return "\n".join(lines) + "\n"
