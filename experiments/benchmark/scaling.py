"""Wall time of one sweep of full-stack runs: 1 process, 2 processes (joblib), batched (1 or 2
processes).

Runs ``admittance-bench -m experiment=full_stack seed=range(0,N) ...`` with each launcher, in
turn, into a temporary sweep folder, and times each command (the whole command: start-up, Hydra,
every run's files). Checks that every run's ``metrics.json`` is the same with every launcher (the
batched launcher must not change a result), then prints a Markdown table and writes
``scaling.json`` beside this file.

    python experiments/benchmark/scaling.py                    # 64 runs, the short setting
    python experiments/benchmark/scaling.py --runs 16 --launchers basic batched
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SHORT = ["experiment.full_stack.settle_s=2.0", "experiment.full_stack.duration_s=3.0",
         "experiment.full_stack.eval_start_s=1.0"]  # fmt: skip
LAUNCHERS = {
    "basic": ["hydra/launcher=basic"],
    "joblib": ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"],
    "batched": ["hydra/launcher=batched"],
    "batched_2threads": ["hydra/launcher=batched", "hydra.launcher.nthread=2"],
    "batched_2processes": ["hydra/launcher=batched", "hydra.launcher.n_jobs=2"],
}
LABELS = {
    "basic": "1 process (basic launcher)",
    "joblib": "2 processes (joblib, n_jobs=2)",
    "batched": "batched, 1 process, 1 thread (hydra/launcher=batched)",
    "batched_2threads": "batched, 1 process, 2 physics threads (hydra.launcher.nthread=2)",
    "batched_2processes": "batched, 2 processes of half the batch (hydra.launcher.n_jobs=2)",
}


def command() -> str:
    script = Path(sys.executable).parent / "admittance-bench"
    found = str(script) if script.is_file() else shutil.which("admittance-bench")
    if not found:
        raise SystemExit("admittance-bench is not installed in this environment")
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=64)
    parser.add_argument("--launchers", nargs="+", default=list(LAUNCHERS), choices=list(LAUNCHERS))
    parser.add_argument("--long", action="store_true", help="the default full-stack durations")
    parser.add_argument("--recorder", default="rerun", choices=["rerun", "off"])
    args = parser.parse_args()
    setting = [] if args.long else SHORT
    sweep = ["-m", "experiment=full_stack", f"recorder={args.recorder}",
             "experiment.record_timings=false", f"seed=range(0,{args.runs})", *setting]  # fmt: skip
    rows, metrics = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.launchers:
            folder = Path(tmp) / name
            load = os.getloadavg()[0]
            start = time.perf_counter()
            done = subprocess.run(
                [command(), *sweep, *LAUNCHERS[name], f"hydra.sweep.dir={folder}"],
                capture_output=True, text=True, check=False,
            )  # fmt: skip
            wall = time.perf_counter() - start
            if done.returncode != 0:
                raise SystemExit(f"{name} failed:\n{done.stderr[-3000:]}")
            runs = sorted(folder.glob("*/metrics.json"), key=lambda p: int(p.parent.name))
            metrics[name] = [p.read_text() for p in runs]
            ok = sum(json.loads(m)["status"] == "ok" for m in metrics[name])
            rows.append({"launcher": name, "label": LABELS[name], "wall_s": wall,
                         "runs": len(runs), "runs_ok": ok, "load_before": load})  # fmt: skip
            print(f"{name}: {wall:.1f} s, {ok}/{len(runs)} ok (load {load:.2f})", flush=True)
    first = args.launchers[0]
    same = {name: metrics[name] == metrics[first] for name in args.launchers}
    base = rows[0]["wall_s"]
    print(f"\n{args.runs} full-stack runs ({'default' if args.long else 'short'} setting, "
          f"recorder={args.recorder}); metrics.json identical to {first}'s: {same}\n")  # fmt: skip
    print("| launcher | wall time [s] | per run [s] | speed-up |")
    print("| --- | ---: | ---: | ---: |")
    for row in rows:
        print(f"| {row['label']} | {row['wall_s']:.1f} | {row['wall_s'] / row['runs']:.2f} | "
              f"{base / row['wall_s']:.2f}x |")  # fmt: skip
    out = {"runs": args.runs, "setting": sweep, "rows": rows, "identical_metrics": same}
    (HERE / "scaling.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
