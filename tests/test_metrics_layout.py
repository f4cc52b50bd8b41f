"""metrics.json layout 2 (blocks keyed by the stack's role) and ``controller_view``, which reads
layout 2 and the earlier layout 1 (blocks keyed by controller name) alike."""

from __future__ import annotations

import json
from pathlib import Path

from admittance_bench.metrics.layout import METRICS_VERSION
from admittance_bench.report.runs import controller_view, read_run
from admittance_bench.report.tasks import run_rows
from admittance_bench.run.app import run
from admittance_bench.run.compose import compose_config

CONFIG = {
    "baseline_outer": {"name": "lqr"}, "outer": {"name": "critic"},
    "baseline_inner": {"name": "rbfnn"}, "inner": {"name": "prbfnn"},
}  # fmt: skip

# a press3d run folder as written before the layout change (layout 1)
OLD = {
    "experiment": "press3d", "status": "ok", "reason": "", "seed": 0, "config": CONFIG,
    "press3d": {
        "admittance": {"lqr": {"cost": 2.0}, "critic": {"cost": 3.0}},
        "tracking": {"rbfnn": {"rms_error_rad": 0.2}, "prbfnn": {"rms_error_rad": 0.1}},
        "task": {"lqr+rbfnn": {"path_error_rms_m": 0.02},
                 "critic+prbfnn": {"path_error_rms_m": 0.01}},
    },
}  # fmt: skip
# the same numbers in layout 2
NEW = {
    "metrics_version": 2, "experiment": "press3d", "status": "ok", "reason": "", "seed": 0,
    "press3d": {
        "admittance": {"baseline": {"controller": "lqr", "cost": 2.0},
                       "proposed": {"controller": "critic", "cost": 3.0}},
        "tracking": {"baseline": {"controller": "rbfnn", "rms_error_rad": 0.2},
                     "proposed": {"controller": "prbfnn", "rms_error_rad": 0.1}},
        "task": {"baseline": {"outer": "lqr", "inner": "rbfnn", "path_error_rms_m": 0.02},
                 "proposed": {"outer": "critic", "inner": "prbfnn", "path_error_rms_m": 0.01}},
    },
}  # fmt: skip


def _numbers(view: dict) -> dict:
    """Every block's label, role and numbers, without the names the view adds."""
    return {
        loop: {
            label: {k: v for k, v in block.items() if k not in ("controller", "outer", "inner")}
            for label, block in blocks.items()
        }
        for loop, blocks in view["press3d"].items()
    }


def test_both_layouts_give_one_view() -> None:
    old, new = _numbers(controller_view(OLD)), _numbers(controller_view(NEW))
    assert old == new
    assert new["admittance"] == {
        "lqr": {"role": "baseline", "cost": 2.0}, "critic": {"role": "proposed", "cost": 3.0},
    }  # fmt: skip
    assert new["task"]["critic+prbfnn"] == {"role": "proposed", "path_error_rms_m": 0.01}
    assert run_rows(OLD) == run_rows(NEW)
    assert run_rows(NEW)[("press3d", "outer", "critic")]["cost_as_run_vs_lqr"] == 1.5


def test_the_view_of_a_view_is_itself() -> None:
    for metrics in (OLD, NEW):
        once = controller_view(metrics)
        assert controller_view(once) == once


def test_old_layout_without_a_config_keeps_every_block_with_no_role() -> None:
    old = {k: v for k, v in OLD.items() if k != "config"}
    view = controller_view(old)["press3d"]
    assert {b["role"] for b in view["admittance"].values()} == {None}
    assert sorted(view["tracking"]) == ["prbfnn", "rbfnn"]
    # from the run folder's .hydra config instead
    view = controller_view(old, CONFIG)["press3d"]
    assert view["admittance"]["lqr"]["role"] == "baseline"


def test_two_stacks_on_one_controller_keep_both_blocks_under_two_labels() -> None:
    new = json.loads(json.dumps(NEW))
    new["press3d"]["admittance"]["proposed"]["controller"] = "lqr"
    new["press3d"]["task"]["proposed"]["outer"] = "lqr"
    view = controller_view(new)["press3d"]
    assert view["admittance"] == {
        "lqr (baseline)": {"controller": "lqr", "role": "baseline", "cost": 2.0},
        "lqr (proposed)": {"controller": "lqr", "role": "proposed", "cost": 3.0},
    }  # fmt: skip
    assert sorted(view["task"]) == ["lqr (baseline)+rbfnn", "lqr (proposed)+prbfnn"]
    # layout 1 kept the second (proposed) stack's block only: it is read as the proposed one
    old = json.loads(json.dumps(OLD))
    old["config"] = {**CONFIG, "outer": {"name": "lqr"}}
    old["press3d"]["admittance"] = {"lqr": {"cost": 3.0}}
    assert controller_view(old)["press3d"]["admittance"]["lqr"]["role"] == "proposed"


def test_a_run_with_lqr_in_both_stacks_writes_both_blocks(tmp_path: Path) -> None:
    """Both stacks on LQR (to compare inner loops under one outer loop): the two blocks of the
    same controller on the same model are equal, and the report sees two rows."""
    cfg = compose_config([
        "experiment=admittance", "outer=lqr", "recorder=off", "experiment.record_timings=false",
        "experiment.admittance.duration_s=2", "experiment.admittance.eval_start_s=1",
    ])  # fmt: skip
    run(cfg, tmp_path)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    assert on_disk["metrics_version"] == METRICS_VERSION == 2
    block = on_disk["admittance"]
    assert sorted(block) == ["baseline", "proposed"]
    assert block["baseline"]["controller"] == block["proposed"]["controller"] == "lqr"
    assert block["baseline"]["cost"] == block["proposed"]["cost"] > 0
    view = read_run(tmp_path).metrics["admittance"]
    assert sorted(view) == ["lqr (baseline)", "lqr (proposed)"]


def test_the_full_loop_with_lqr_in_both_stacks_keeps_both_outer_blocks() -> None:
    """outer=lqr beside its baseline lqr, the inner loops differing (prbfnn, rbfnn): both
    stacks' blocks, and the table pairs each with its own inner loop."""
    from test_batched import SHORT_STACK, quiet

    from admittance_bench.report.comparison import comparison_tables
    from admittance_bench.run.full_stack import full_stack

    ((block, _),) = full_stack([compose_config([*SHORT_STACK, "outer=lqr"])], quiet)
    outer = block["full_stack"]["admittance"]
    assert {r: b["controller"] for r, b in outer.items()} == {"baseline": "lqr", "proposed": "lqr"}
    assert outer["baseline"]["force_rms_N"] != outer["proposed"]["force_rms_N"]  # two inner loops
    text = comparison_tables({"experiment": "full_stack", "status": "ok", **block})
    assert "lqr (proposed) + PRBFNN vs lqr (baseline) + RBFNN" in text


def test_stacks_with_the_same_controllers_keep_both_series_groups(tmp_path: Path) -> None:
    """outer=lqr beside its baseline lqr (model level): the episode names each stack's group by
    its role, both are written, equal (one controller on one model), and the recorder's reader
    lists both."""
    import numpy as np

    from admittance_bench.record.layout import groups

    cfg = compose_config([
        "experiment=admittance", "outer=lqr", "recorder=off", "experiment.record_timings=false",
        "experiment.admittance.duration_s=2", "experiment.admittance.eval_start_s=1",
    ])  # fmt: skip
    run(cfg, tmp_path)
    with np.load(tmp_path / "trajectories.npz") as npz:
        episode = {k: npz[k] for k in npz.files}
    assert groups(episode) == ["admittance/lqr (baseline)", "admittance/lqr (proposed)"]
    for name in ("time", "x", "force", "gain", "x_r"):
        base, prop = (episode[f"admittance/lqr ({role})/{name}"] for role in ROLES)
        assert base.shape == prop.shape and np.array_equal(base, prop)
    assert not any(k.startswith("admittance/lqr/") for k in episode)


def test_the_full_loop_keeps_both_stacks_series_when_they_use_the_same_controllers() -> None:
    """outer=lqr inner=rbfnn: both stacks are lqr + rbfnn; each keeps its own series."""
    from test_batched import SHORT_STACK, quiet

    from admittance_bench.run.full_stack import SERIES, full_stack

    cfg = compose_config([*SHORT_STACK, "outer=lqr", "inner=rbfnn"])
    ((block, episode),) = full_stack([cfg], quiet)
    for role in ROLES:
        group = f"full_stack/lqr+rbfnn ({role})"
        assert all(f"{group}/{name}" in episode for name in SERIES)
    assert not any(k.startswith("full_stack/lqr+rbfnn/") for k in episode)
    stacks = block["full_stack"]["admittance"]
    assert sorted(stacks) == ["baseline", "proposed"]


def test_a_stack_group_names_its_role_only_when_the_stacks_collide() -> None:
    from admittance_bench.run.stack_names import stack_group

    same = compose_config(["experiment=full_stack", "outer=lqr", "inner=rbfnn"])
    default = compose_config(["experiment=full_stack"])
    keys, other = ("outer", "inner"), ("baseline_outer", "baseline_inner")
    assert stack_group("full_stack", same, keys, other) == "full_stack/lqr+rbfnn (proposed)"
    assert stack_group("full_stack", same, other, keys) == "full_stack/lqr+rbfnn (baseline)"
    assert stack_group("full_stack", default, keys, other) == "full_stack/critic+prbfnn"
    assert stack_group("full_stack", default, other, keys) == "full_stack/lqr+rbfnn"


ROLES = ("baseline", "proposed")
