"""The wall time of whole ``admittance-bench`` runs, this tree against a git ref, in alternation.

Usage::

    python experiments/benchmark/wall.py --ref f556ff8                       # the default run
    python experiments/benchmark/wall.py --ref f556ff8 --rounds 2 --variant "" "recorder=off"
    python experiments/benchmark/wall.py --ref f556ff8 --current main   # two refs, no tree

Each variant is one set of overrides (``""``: the default paper run as a user types it, recorder
on). Each round runs every variant once per side, the side order alternating from round to round;
each run is a fresh process (``python -c`` calling the CLI's ``main`` with the tree imported as
``ab.py`` imports it), timed from its start to its exit: imports, compilation, the run, the
recording and the report, as a user waits for them. The run folders go to a temporary folder.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import ab  # noqa: E402

CHILD = (
    "import sys; from pathlib import Path; sys.path.insert(0, {bench!r}); import ab; "
    "ab._use_tree(Path({tree!r})); from admittance_bench.cli import main; "
    "sys.argv = ['admittance-bench', *{argv!r}]; main()"
)


def run_once(tree: Path, plugin: str | None, overrides: list[str], out: Path) -> float:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if plugin is not None:
        env["ADMITTANCE_BENCH_PLUGIN"] = plugin
    argv = [*overrides, f"hydra.run.dir={out}"]
    code = CHILD.format(bench=str(Path(__file__).resolve().parent), tree=str(tree), argv=argv)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], env=env, cwd=tree, capture_output=True,
                          text=True)  # fmt: skip
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"wall.py: the run in {tree} failed:\n{done.stderr[-3000:]}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ref", required=True, help="git ref to compare with")
    parser.add_argument("--rounds", type=int, default=2, help="alternations (default 2)")
    parser.add_argument("--current", help="time this git ref instead of the working tree")
    parser.add_argument("--variant", nargs="+", default=["", "recorder=off"],
                        help="override sets, a quoted string each ('': default)")  # fmt: skip
    args = parser.parse_args()
    if args.rounds < 1:
        parser.error("--rounds must be an integer >= 1")
    commit, folder = ab.export_ref(args.ref)
    plugin = ab.ref_plugin(folder)
    if args.current:
        current, current_folder = ab.export_ref(args.current)
        current_plugin = ab.ref_plugin(current_folder)
        sides = {"current": (current_folder, current_plugin), "ref": (folder, plugin)}
        names = {"current": f"{args.current} ({current[:7]})"}
    else:
        dirty = "+" if ab._git("status", "--porcelain") else ""
        sides = {"current": (ab.ROOT, None), "ref": (folder, plugin)}
        names = {"current": f"current ({ab._git('rev-parse', '--short', 'HEAD')}{dirty})"}
    names["ref"] = f"{args.ref} ({commit[:7]})"
    walls: dict[tuple[str, str], list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            order = ["current", "ref"] if r % 2 == 0 else ["ref", "current"]
            for variant in args.variant:
                for side in order:
                    out = Path(tmp) / f"{side}-{r}-{len(walls)}"
                    print(f"round {r + 1}/{args.rounds}: {names[side]} {variant!r}",
                          file=sys.stderr, flush=True)  # fmt: skip
                    wall = run_once(*sides[side], variant.split(), out)
                    walls.setdefault((variant, side), []).append(wall)
    print(ab.host_line())
    print(f"python experiments/benchmark/wall.py {' '.join(sys.argv[1:])}")
    print(f"wall time [s] of one whole run, medians of {args.rounds} alternating rounds\n")
    print(f"| `admittance-bench` | {names['current']} | {names['ref']} | ref / current |")
    print("|---|---:|---:|---:|")
    for variant in args.variant:
        cells = []
        for side in ("current", "ref"):
            values = walls[(variant, side)]
            spread = ", ".join(f"{v:.1f}" for v in values)
            cells.append((statistics.median(values), f"{statistics.median(values):.1f} ({spread})"))
        label = variant or "(default)"
        print(f"| {label} | {cells[0][1]} | {cells[1][1]} | {cells[1][0] / cells[0][0]:.2f}× |")


if __name__ == "__main__":
    main()
