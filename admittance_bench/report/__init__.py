"""Run folders to tables and plots: ``admittance-bench-report`` and the per-run comparison table.

``comparison_tables(metrics)`` formats one run's two comparisons beside the paper's numbers
(``table.md``); ``write_report(dirs, out_dir)`` aggregates many runs (mean ± std over seeds).
"""

from admittance_bench.report.comparison import comparison_tables

__all__ = ["comparison_tables"]
