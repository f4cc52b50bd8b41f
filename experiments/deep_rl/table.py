"""The deep RL table of README.md from the run folders of the sweeps it lists.

    python experiments/deep_rl/table.py RATE_MAP_RUN SWEEP [SWEEP ...]

reads every ``metrics.json`` of experiment=train_rl under the sweep folders and the
``rate_map`` block of the rate map's run, and prints one Markdown row per (learner, observe,
rate): mean ± std over seeds of the gain error against (27) and of the greedy cost ratio, the
samples used and the training wall time.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np


def _pm(values: list[float], scale: float = 1.0, digits: str = ".3g") -> str:
    v = scale * np.array(values, dtype=float)
    return f"{v.mean():{digits}} ± {v.std():{digits}}"


def main(rate_map: str, *sweeps: str) -> None:
    rows: dict[tuple[str, str, float], list[dict]] = defaultdict(list)
    seen: set[str] = set()  # a run in two sweeps (the same config) counts once
    for sweep in sweeps:
        for path in sorted(Path(sweep).glob("*/metrics.json")):
            m = json.loads(path.read_text())
            if m.get("config_hash") in seen:
                continue
            seen.add(m.get("config_hash"))
            if m.get("status") != "ok":
                print(f"<!-- {path}: {m.get('status')} {m.get('reason')} -->")
                continue
            b = m["train_rl"]
            rate = float(m["config"]["env"]["rate"])
            rows[(b["algo"], b["observe"], rate)].append(b)
    print(
        "| learner | observe | env.rate | gain error vs (27) [%] | greedy cost ratio | "
        "samples used | training wall time [s] |"
    )
    print("|---|---|---|---|---|---|---|")
    for (algo, observe, rate), bs in sorted(rows.items(), key=lambda kv: (-kv[0][2], kv[0])):
        print(
            f"| {algo} ({len(bs)} seeds) | {observe} | {rate:g} | "
            f"{_pm([b['gain_rel_error_mean'] for b in bs], 100)} | "
            f"{_pm([b['cost_ratio'] for b in bs], 1, '.4f')} | "
            f"{bs[0]['samples_used']} ({bs[0]['episodes_used']} episodes) | "
            f"{_pm([b['train_time_s'] for b in bs], 1, '.0f')} |"
        )
    block = json.loads((Path(rate_map) / "metrics.json").read_text())["rate_map"]
    for learner, by_rate in block["summary"].items():
        for rate, s in sorted(by_rate.items(), key=lambda kv: -float(kv[0])):
            g, c = s["gain_rel_error_mean"], s["cost_ratio"]
            print(
                f"| {learner} (3 seeds) | none | {float(rate):g} | "
                f"{100 * g[0]:.3g} ± {100 * g[1]:.2g} | {c[0]:.4f} ± {c[1]:.4f} | "
                "2000 (one episode, online) | - |"
            )


if __name__ == "__main__":
    main(*sys.argv[1:])
