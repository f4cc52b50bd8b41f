"""The recording's layout itself: every experiment has one, and every plot in it can be read.

Checked on the ``rerun.blueprint`` objects the recorder embeds, for episodes holding every series
the loops write (their ``SERIES`` tables, the greedy replays, two stacks each): every view's
lines share one unit, which its title states; no view has more than ``MAX_LINES`` lines; the
legend is hidden and the lines are named in the title; a spike does not set a view's range and is
marked where it happens; the full loop's force is plotted in N beside its greedy replay.
"""

from __future__ import annotations

import numpy as np
import pytest
import rerun.blueprint as rrb

from admittance_bench.config.parts import experiments
from admittance_bench.record import blueprint as bp
from admittance_bench.record.layout import column_labels, entity_path, plotted_series
from admittance_bench.record.panels import MARKS, MAX_LINES, UNITS, bulk_band
from admittance_bench.record.rate_map import rate_map_blueprint
from admittance_bench.report.runs import controller_view
from admittance_bench.run import full_stack, interaction

T = 400
ADMITTANCE = {"x": (), "x_d": (), "x_r": (), "force": (), "gain": (2,), "gain_lqr": (2,),
              "greedy_force": (), "oracle_force": (), "greedy_x_r": ()}  # fmt: skip
TRACKING = {"q": (7,), "q_d": (7,), "joint_error": (), "F": (), "F_hat": (), "nodes": (),
            "weights": (16,)}  # fmt: skip
GREEDY_N = {"greedy_force_N": (), "oracle_force_N": (), "greedy_x_r": ()}


def _groups(rng, prefix: str, names: dict, stacks=("critic+prbfnn", "lqr+rbfnn")) -> dict:
    ep = {}
    for stack in stacks:
        g = f"{prefix}/{stack}"
        ep[f"{g}/time"] = np.arange(T) * 0.01
        ep |= {
            f"{g}/{n}": rng.normal(size=(T, *shape)) for n, shape in names.items() if n != "time"
        }
    return ep


def episode(experiment: str) -> dict[str, np.ndarray]:
    """Every series the loops of ``experiment`` write, random values, two stacks per part."""
    rng = np.random.default_rng(1)
    fs = dict(full_stack.SERIES) | GREEDY_N | {"gain_lqr": (2,)}
    task = dict(interaction.SERIES) | {"gain_lqr": (2,)}
    parts = {
        "tracking": lambda: _groups(rng, "tracking", TRACKING, ("rbfnn", "prbfnn")),
        "admittance": lambda: _groups(rng, "admittance", ADMITTANCE, ("lqr", "critic")),
        "full_stack": lambda: _groups(rng, "full_stack", fs),
        "press3d": lambda: _groups(rng, "press3d", task),
        "wipe": lambda: _groups(rng, "wipe", task),
    }
    ep: dict[str, np.ndarray] = {}
    for part in experiments()[experiment]:
        ep |= parts[part]()
    return ep


def views(container) -> list:
    """Every view under a blueprint container, depth first."""
    out = []
    for item in container.contents:
        out += views(item) if isinstance(item, rrb.Container) else [item]
    return out


def tabs(layout: rrb.Blueprint) -> list[str]:
    return [tab.name for tab in layout.root_container.contents]


def series_of(ep: dict[str, np.ndarray]) -> dict[str, str]:
    """{entity: short series name} of every plotted line, built independently of the layout."""
    by_group, _ = plotted_series(ep)
    out = {}
    for g, series in by_group.items():
        for name, values in series.items():
            if values.ndim == 1:
                out[entity_path(g, name)] = name
            else:
                for c in column_labels(name, values.shape[1]):
                    out[entity_path(g, name, c)] = name
    return out


LAID_OUT = [name for name in experiments() if name not in bp.OWN_RECORDING]


def test_every_experiment_has_its_layout():
    assert set(LAID_OUT) <= set(bp.LAYOUTS)
    assert set(experiments()) == set(LAID_OUT) | set(bp.OWN_RECORDING)
    paper = tabs(bp.blueprint(episode("paper"), "paper"))
    assert paper == [
        "3D scene", "Tracking (Figs. 6-7)", "Approximation (Figs. 8-10)", "Weights (Figs. 11-12)",
        "Nodes", "x_d, x_r (Figs. 13-14)", "Force (Fig. 15)", "Gains (Fig. 16)",
    ]  # fmt: skip
    assert tabs(bp.blueprint(episode("press3d"), "press3d"))[:2] == ["3D scene", "Contact force"]
    assert "Friction" in tabs(bp.blueprint(episode("wipe"), "wipe"))
    assert "Tracking (Figs. 6-7)" not in tabs(bp.blueprint(episode("admittance"), "admittance"))


@pytest.mark.parametrize("experiment", LAID_OUT)
def test_every_view_has_one_unit_in_its_title_and_few_lines(experiment):
    ep = episode(experiment)
    entities = series_of(ep)
    plots = [v for v in views(bp.blueprint(ep, experiment).root_container)]
    plots = [v for v in plots if isinstance(v, rrb.TimeSeriesView)]
    assert len(plots) >= 3
    for v in plots:
        lines = [e for e in v.contents if not e.startswith(MARKS)]
        assert lines, v.name
        units = {UNITS[entities[e]] for e in lines}  # KeyError: a line of no known series
        assert len(units) == 1, (v.name, units)
        assert f"[{units.pop()}]" in v.name
        assert len(lines) <= MAX_LINES, (v.name, len(lines))
        legend = v.properties["PlotLegend"]
        if legend.visible.as_arrow_array().to_pylist() == [False] and len(lines) > 1:
            assert v.name.count("(") >= len(lines), v.name  # named in the title instead


def test_force_is_plotted_in_newtons_per_part_beside_the_greedy_replay():
    ep = episode("paper")
    layout = bp.blueprint(ep, "paper")
    (force_tab,) = [t for t in layout.root_container.contents if t.name == "Force (Fig. 15)"]
    shown = {e: v.name for v in views(force_tab) for e in v.contents}
    g = entity_path("full_stack", "critic+prbfnn")
    assert f"{g}/force_N" in shown and f"{g}/greedy_force_N" in shown
    assert f"{g}/force" not in shown  # the force over the force scale is not plotted
    assert "greedy replay" in shown[f"{g}/force_N"]
    # the model level and the full loop never share a panel
    for title in shown.values():
        assert not ("admittance/" in title and "full_stack/" in title)
    assert shown[f"{g}/force_N"].startswith("full_stack/critic+prbfnn: force [N]")


def test_gains_per_learner_norm_against_the_lqr_then_components():
    ep = episode("admittance")
    (gains,) = [
        t for t in bp.blueprint(ep, "admittance").root_container.contents
        if t.name == "Gains (Fig. 16)"
    ]  # fmt: skip
    names = [v.name for v in views(gains)]
    # admittance/lqr has random gains here, unlike the LQR gain: both are learners
    assert any(n.startswith("admittance/critic: gain norm") for n in names)
    ep["admittance/lqr/gain"] = ep["admittance/lqr/gain_lqr"]  # the LQR row follows the LQR
    (gains,) = [
        t for t in bp.blueprint(ep, "admittance").root_container.contents
        if t.name == "Gains (Fig. 16)"
    ]  # fmt: skip
    names = [v.name for v in views(gains)]
    assert [n.split(" [")[0] for n in names] == [
        "admittance/critic: gain norm",
        "admittance/critic: gains",
    ]
    (components,) = [v for v in views(gains) if "gains" in v.name]
    assert components.contents == [
        entity_path("admittance/critic", n, c) for n in ("gain", "gain_lqr")
        for c in ("iota_x", "iota_d")
    ]  # fmt: skip


def test_a_spike_does_not_set_the_range_and_is_marked_where_it_happens():
    t = np.arange(1000) * 0.01
    rng = np.random.default_rng(2)
    gain_lqr = np.column_stack([np.full(1000, -0.8), np.full(1000, 0.45)])
    gain = gain_lqr + 0.05 * rng.normal(size=(1000, 2))
    gain[600, 0] = 11.0  # one spike, 20x the bulk
    ep = {"admittance/critic/time": t, "admittance/critic/gain": gain,
          "admittance/critic/gain_lqr": gain_lqr}  # fmt: skip
    layout, marks = bp.build(ep, "admittance")
    (components,) = [
        v for v in views(layout.root_container) if v.name.startswith("admittance/critic: gains")
    ]
    lo, hi = components.properties["ScalarAxis"].range.as_arrow_array().to_pylist()[0]
    others = np.concatenate([np.delete(gain[:, 0], 600), gain[:, 1], gain_lqr.ravel()])
    assert lo <= others.min() and others.max() <= hi  # every sample but the spike is in range
    assert hi < 11.0 and hi - lo < 3 * np.ptp(others)  # the bulk's range, not the spike's
    high = f"{MARKS}{entity_path('admittance/critic', 'gain', 'iota_x')}/high"
    assert high in components.contents
    time, value = marks[high]
    np.testing.assert_allclose(time, [6.0])
    np.testing.assert_allclose(value, [hi])
    # the norm carries the spike too; a view without one keeps the viewer's own fit
    (norms,) = [v for v in views(layout.root_container) if "gain norm" in v.name]
    assert any(e.startswith(MARKS) for e in norms.contents)
    ep["admittance/critic/gain"][600, 0] = gain_lqr[600, 0]
    layout, marks = bp.build(ep, "admittance")
    assert not marks
    assert all("ScalarAxis" not in v.properties for v in views(layout.root_container))


def test_bulk_band_is_the_whole_range_without_spikes():
    v = np.linspace(-1.0, 3.0, 500)
    assert bulk_band(v) == (-1.0, 3.0, False)
    v[10] = 1e6
    lo, hi, spiky = bulk_band(v)
    assert spiky and hi < 10.0 and lo <= -1.0
    assert bulk_band(np.full(4, np.nan)) is None


def test_each_stack_with_its_own_robot_gets_a_3d_view():
    ep = episode("full_stack")
    for stack in ("critic+prbfnn", "lqr+rbfnn"):
        g = f"full_stack/{stack}/robot"
        ep |= {f"{g}/time": np.arange(5.0), f"{g}/xpos": np.zeros((5, 3, 3)),
               f"{g}/xquat": np.zeros((5, 3, 4))}  # fmt: skip
    layout = bp.blueprint(ep, "full_stack")
    scene = layout.root_container.contents[0]
    spatial = [v for v in views(scene) if isinstance(v, rrb.Spatial3DView)]
    assert [v.name for v in spatial] == ["full_stack/critic+prbfnn", "full_stack/lqr+rbfnn"]
    assert "+ /world/robots/full_stack_critic\\+prbfnn/**" in spatial[0].contents


def test_rate_map_views_state_their_unit_and_have_few_lines():
    learners = ["critic", "critic_time_local", "critic_bank", "identified", "dare"]
    layout = rate_map_blueprint(learners, [1.0, 0.4, 0.2])
    plots = [v for v in views(layout.root_container) if isinstance(v, rrb.TimeSeriesView)]
    assert len(plots) == 3 * 2  # per score: the critics, then identified and dare
    shown = []
    for v in plots:
        assert "[1]" in v.name and len(v.contents) <= MAX_LINES
        assert v.properties["PlotLegend"].visible.as_arrow_array().to_pylist() == [False]
        shown += v.contents
    assert sorted(shown) == sorted(
        f"/rate_map/{s}/{n}" for s in ("gain_rel_error_mean", "gain_rel_error_dare_mean",
                                       "cost_ratio") for n in learners
    )  # fmt: skip


def test_the_admittance_loop_records_the_replays_the_metrics_score():
    from admittance_bench.env.presets import discrete_sequence
    from admittance_bench.run.admittance import run_admittance
    from admittance_bench.run.compose import compose_config

    cfg = compose_config([
        "experiment=admittance", "recorder=off", "experiment.admittance.duration_s=3.0",
        "experiment.admittance.eval_start_s=1.0",
    ])  # fmt: skip
    metrics, ep = run_admittance(cfg, lambda _: None)
    period = float(cfg.env.period_s)
    A_e, B_e = discrete_sequence(cfg.env, int(round(3.0 / period)))
    for c in ("lqr", "critic"):
        g = f"admittance/{c}"
        x, f = ep[f"{g}/greedy_x_r"], ep[f"{g}/greedy_force"]
        iota, xd = ep[f"{g}/gain"], ep[f"{g}/x_d"]
        # where iota_x != 0 (x_r is x_d where it is 0, as in the run), x_r is the replay's own
        # state: f_k = iota_k [x_k, x_d,k] and x_{k+1} = a_k x_k + b_k f_k
        live = np.abs(iota[:, 0]) >= 1e-9
        assert live.sum() > 100
        np.testing.assert_allclose(f[live], (iota[:, 0] * x + iota[:, 1] * xd)[live], atol=1e-9)
        step = live[1:] & live[:-1]
        predicted = A_e[:-1] * x[:-1] + B_e[:-1] * f[:-1]
        np.testing.assert_allclose(x[1:][step], predicted[step], rtol=1e-9, atol=1e-9)
        # what the metrics score is this replay's force (over the whole episode, as force_rms_N)
        block = controller_view(metrics)["admittance"][c]
        assert block["greedy_force_rms_N"] == pytest.approx(np.sqrt(np.mean(f**2)), rel=1e-9)
        assert block["greedy_force_peak_abs_N"] == pytest.approx(np.abs(f).max(), rel=1e-9)
    # the LQR explores nothing: its run is its own greedy replay and the oracle's
    lqr = "admittance/lqr"
    np.testing.assert_allclose(ep[f"{lqr}/greedy_force"], ep[f"{lqr}/force"], atol=1e-9)
    np.testing.assert_allclose(ep[f"{lqr}/oracle_force"], ep[f"{lqr}/force"], atol=1e-9)
