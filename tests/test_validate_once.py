"""One command-line run validates its config once (the check before Hydra, not again in the run)
and builds the critic once (the check before the run validates its parameters through the class).

The run goes through ``cli.main`` in a child process: Hydra configures logging and the working
directory of the process it runs in, which must not leak into the other tests of a worker.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

COUNTING_RUN = """
import functools, json, sys
from admittance_bench import cli
from admittance_bench.config import validate as validation
from admittance_bench.control.outer import CriticController

counts = {"validated": 0, "critic": 0, "critic_checked": 0}
checks, init = validation._validate, CriticController.__init__
parameters = CriticController.check_parameters.__func__

def counted_checks(cfg):
    counts["validated"] += 1
    checks(cfg)

def counted_init(self, *args, **kwargs):
    counts["critic"] += 1
    init(self, *args, **kwargs)

def counted_parameters(cls, **params):
    counts["critic_checked"] += 1
    return parameters(cls, **params)

validation._validate = counted_checks
# with the constructor's signature: the config schema is read from it
CriticController.__init__ = functools.wraps(init)(counted_init)
CriticController.check_parameters = classmethod(counted_parameters)
sys.argv = ["admittance-bench", *sys.argv[2:]]
try:
    cli.main()
finally:
    with open(COUNTS, "w") as f:
        json.dump(counts, f)
"""


def test_one_cli_run_validates_once_and_builds_the_critic_once(tmp_path: Path) -> None:
    counts_file = tmp_path / "counts.json"
    script = COUNTING_RUN.replace("COUNTS", repr(str(counts_file)))
    argv = ["experiment=admittance", "outer=critic", "recorder=off",
            "experiment.admittance.duration_s=2", "experiment.admittance.eval_start_s=1",
            f"hydra.run.dir={tmp_path / 'run'}"]  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    done = subprocess.run([sys.executable, "-c", script, "--", *argv], env=env,
                          capture_output=True, text=True, timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "run" / "metrics.json").is_file()
    counts = json.loads(counts_file.read_text())
    assert counts["validated"] == 1
    # the check before the run validates the critic's parameters through the class (no
    # instance); the run builds it once, and its constructor applies the same check
    assert counts["critic"] == 1
    assert counts["critic_checked"] == 2
