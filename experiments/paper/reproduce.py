"""Regenerate the results section of experiments/paper/README.md from fresh runs.

    python experiments/paper/reproduce.py                 # seeds 0 1 2, a few minutes
    python experiments/paper/reproduce.py --seeds 0 --out /tmp/paper

Runs ``experiment=paper`` (Sec. IV-A, Sec. IV-B, Fig. 1) for every seed, aggregates them with the
report (mean ± sample std over seeds), and rewrites the part of README.md between the
``results`` markers. Everything else in README.md is prose or generated from results files
(``results.py``; the model-level Sec. IV-B on ``env=constant`` and ``env=slow`` is one of them)
and stays as it is.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from admittance_bench.report.aggregate import group_runs
from admittance_bench.report.cli import read_runs, write_report
from admittance_bench.report.comparison import comparison_tables
from admittance_bench.report.tables import unflatten
from admittance_bench.run.app import run
from admittance_bench.run.compose import compose_config

HERE = Path(__file__).resolve().parent
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"
CASES = {"paper": ["experiment=paper"]}


def body(markdown: str) -> str:
    """comparison_tables output without its status line."""
    return markdown.split("\n", 1)[1].strip()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--seeds", type=int, nargs="+", default=[0, 1, 2], help="seeds of the sweep"
    )
    parser.add_argument("--out", type=Path, default=HERE / "runs", help="the sweep's folder")
    parser.add_argument(
        "--readme", type=Path, default=HERE / "README.md", help="README whose tables are updated"
    )
    args = parser.parse_args()

    for case, overrides in CASES.items():
        for seed in args.seeds:
            cfg = compose_config([*overrides, f"seed={seed}", "recorder=off"])
            run(cfg, args.out / case / f"seed{seed}")
    write_report([args.out], args.out / "report", plots=True)

    sections = [
        f"Seeds {', '.join(map(str, args.seeds))}; mean ± std over seeds. Regenerate with "
        "`python experiments/paper/reproduce.py`.",
        "",
    ]
    titles = {
        "paper": "`admittance-bench` (experiment=paper), env=paper (eq. (76))",
    }
    for case in CASES:
        groups = group_runs(read_runs([args.out / case], progress=False))
        for group in groups:
            nested = unflatten(group.summaries())
            nested |= {"experiment": group.experiment, "status": "ok"}
            # Sec. IV-A, Sec. IV-B and the full loop's table (Fig. 1), each once
            sections += [f"### {titles[case]}", "", body(comparison_tables(nested, 4)), ""]
            failed = [r for r in group.runs if not r.ok]
            if failed:
                sections += [
                    f"Not ok: {', '.join(f'{r.path} ({r.status}: {r.reason})' for r in failed)}",
                    "",
                ]
    text = args.readme.read_text(encoding="utf-8")
    block = BEGIN + "\n" + "\n".join(sections).rstrip() + "\n" + END
    text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S)
    args.readme.write_text(text, encoding="utf-8")
    print(f"wrote {args.readme}")


if __name__ == "__main__":
    main()
