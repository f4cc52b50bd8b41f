"""experiments/suite/leaderboard.py: the report's suite cells, one row per task, config and stack,
read from run folders of either metrics layout."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "experiments" / "suite" / "leaderboard.py"
HEADER = "task,loop,group,config,controller,metric,n,mean,std,seeds,conditions,variant\n"


def _rows(path: Path, lines: list[tuple[str, str, str, str, float, str]]) -> None:
    """(group, config, controller, metric, mean, std) board rows of a tasks.csv."""
    body = "".join(
        f"press3d,board,{group},{config},{stack},{metric},3,{mean!r},{std},0 1 2,,\n"
        for group, config, stack, metric, mean, std in lines
    )
    path.write_text(HEADER + body, encoding="utf-8")


def _table(path: Path, capsys: pytest.CaptureFixture[str]) -> dict[str, list[str]]:
    spec = importlib.util.spec_from_file_location("leaderboard", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(str(path))
    out = {}
    for line in capsys.readouterr().out.splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        out[cells[2]] = cells[3:]
    return out


def test_layout_2_keeps_both_stacks_cells_where_they_share_a_controller(tmp_path, capsys) -> None:
    """outer=lqr in both stacks: the report labels them by role; each has its own cells."""
    config = "outer=lqr"
    _rows(tmp_path / "tasks.csv", [
        ("G1", config, "lqr (baseline)+rbfnn", "force_rms_N", 3.085, "0.1"),
        ("G1", config, "lqr (baseline)+rbfnn", "cost_as_run_vs_lqr", 1.0, ""),  # one seed
        ("G1", config, "lqr (proposed)+prbfnn", "force_rms_N", 2.084, "0.2"),
        ("G1", config, "lqr (proposed)+prbfnn", "cost_as_run_vs_lqr", 0.7993, "0.01"),
    ])  # fmt: skip
    table = _table(tmp_path / "tasks.csv", capsys)
    assert set(table) == {"lqr+rbfnn", "lqr+prbfnn"}
    force, cost = 1, 2  # columns after rms_error_rad
    assert table["lqr+rbfnn"][force] == "3.085 ± 0.1" and table["lqr+rbfnn"][cost] == "1"
    assert table["lqr+prbfnn"][force] == "2.084 ± 0.2"
    assert table["lqr+prbfnn"][cost] == "0.7993 ± 0.01"
    assert table["lqr+rbfnn"][0] == "—"  # no inner row given


def test_layout_1_blanks_the_baseline_loop_it_shared_with_the_second_stack(tmp_path, capsys):
    """Before layout 2 the baseline's block of a shared name was the second stack's: "—"."""
    config = "outer=lqr"
    _rows(tmp_path / "tasks.csv", [
        ("G1", config, "lqr+rbfnn", "force_rms_N", 2.084, "0.2"),  # the second stack's block
        ("G1", config, "lqr+rbfnn", "rms_error_rad", 0.0085, "0"),
        ("G1", config, "lqr+prbfnn", "force_rms_N", 2.084, "0.2"),
    ])  # fmt: skip
    table = _table(tmp_path / "tasks.csv", capsys)
    assert table["lqr+rbfnn"][:2] == ["0.0085 ± 0", "—"]
    assert table["lqr+prbfnn"][1] == "2.084 ± 0.2"
