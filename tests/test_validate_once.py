"""One command-line run validates its config once and builds each controller once per stack that
uses it; the check before the run builds none of the built-in controllers (each class checks its
parameters through its ``check_parameters``, without an instance).

The runs go through ``cli.main`` in a child process: Hydra configures logging and the working
directory of the process it runs in, which must not leak into the other tests of a worker. The
child counts the calls of every built-in controller class (``config.schema.CONTROLLERS``): its
constructor's (``__init__``, the outermost call per instance, by the instance's exact class) and
its ``check_parameters`` (by the class it is called on), counted apart before, inside and after
the validation.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from admittance_bench.config import validate as validation
from admittance_bench.config.schema import CONTROLLERS
from admittance_bench.rl import checkpoint as ckpt
from admittance_bench.run.compose import compose_config

COUNTING_RUN = """
import collections, functools, json, sys
import hydra.utils
from admittance_bench import cli
from admittance_bench.config import validate as validation
from admittance_bench.config.schema import CONTROLLERS

counts = {"validated": 0}
phase = ["before"]  # "check": inside the validation; "run": after it
built = collections.defaultdict(collections.Counter)  # phase -> class -> constructions
checked = collections.defaultdict(collections.Counter)  # phase -> class -> check_parameters
constructing = set()  # ids of the instances whose outermost __init__ runs
checks = validation._validate

def counted_checks(cfg):
    counts["validated"] += 1
    phase[0] = "check"
    try:
        checks(cfg)
    finally:
        phase[0] = "run"

def counting_init(init):
    def counted(self, *args, **kwargs):
        outermost = id(self) not in constructing
        if outermost:
            built[phase[0]][type(self).__name__] += 1
            constructing.add(id(self))
        try:
            init(self, *args, **kwargs)
        finally:
            if outermost:
                constructing.discard(id(self))
    return functools.wraps(init)(counted)  # the config schema reads the constructor's signature

def counting_check(check):
    def counted(cls, **params):
        if not constructing:  # the constructor's own call is not a check before the run
            checked[phase[0]][cls.__name__] += 1
        return check(cls, **params)
    return classmethod(functools.wraps(check)(counted))

classes = {hydra.utils.get_class(t) for group in CONTROLLERS.values() for t in group.values()}
owners = {(k, name) for cls in classes for name in ("__init__", "check_parameters")
          for k in cls.__mro__[:-1] if name in vars(k)}
for owner, name in owners:  # each function once, where it is defined
    if name == "__init__":
        owner.__init__ = counting_init(owner.__init__)
    else:
        owner.check_parameters = counting_check(vars(owner)["check_parameters"].__func__)
validation._validate = counted_checks
sys.argv = ["admittance-bench", *sys.argv[2:]]
try:
    cli.main()
finally:
    with open(COUNTS, "w") as f:
        json.dump({**counts, "built": built, "checked": checked}, f)
"""


def _counted_run(tmp_path: Path, argv: list[str]) -> dict[str, Any]:
    """The counts of one CLI run of ``argv`` (recorder off), which must end ok."""
    counts_file = tmp_path / "counts.json"
    script = COUNTING_RUN.replace("COUNTS", repr(str(counts_file)))
    argv = [*argv, "recorder=off", f"hydra.run.dir={tmp_path / 'run'}"]
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    done = subprocess.run([sys.executable, "-c", script, "--", *argv], env=env,
                          capture_output=True, text=True, timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "ok", metrics["status"]
    return json.loads(counts_file.read_text())


@pytest.mark.parametrize(
    ("argv", "stacks"),
    [
        # the paper's admittance part: the critic (outer) against the LQR (baseline_outer)
        (["experiment=admittance", "outer=critic", "outer@baseline_outer=lqr",
          "experiment.admittance.duration_s=2", "experiment.admittance.eval_start_s=1"],
         {"LQRController": 1, "CriticController": 1}),
        # Fig. 1 in MuJoCo, both stacks: outer loop, CLIK, inner loop each
        (["experiment=full_stack", "experiment.full_stack.duration_s=1",
          "experiment.full_stack.eval_start_s=0.5"],
         {"LQRController": 1, "CriticController": 1, "Clik": 2, "RbfnnController": 1,
          "PrbfnnController": 1}),
    ],
    ids=["admittance", "full_stack"],
)  # fmt: skip
def test_one_cli_run_validates_once_and_builds_each_controller_once_per_stack(
    tmp_path: Path, argv: list[str], stacks: dict[str, int]
) -> None:
    counts = _counted_run(tmp_path, argv)
    assert counts["validated"] == 1
    # nothing is built before or during the check: only the run builds, once per stack
    assert counts["built"].get("before", {}) == {}
    assert counts["built"].get("check", {}) == {}
    assert counts["built"]["run"] == stacks
    # the check before the run checked every class the run builds, through the class
    assert set(counts["checked"]["check"]) == set(stacks)
    assert counts["checked"].get("run", {}) == {}


def _policy_folder(folder: Path) -> Path:
    """A checkpoint of a linear policy on chi (``observe: none``), as experiment=train_rl saves."""
    folder.mkdir()
    meta = {"observe": "none", "history": 0, "action_scale": 1.0}
    ckpt.save(folder, ckpt.MlpPolicy((np.array([[0.3, -0.5]]),), (np.zeros(1),), meta))
    return folder


def test_the_check_before_a_run_builds_no_built_in_controller(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every option of the controller groups, in the stacks of experiment=full_stack (and the
    inner loops also on the seven joints of press3d): checked by its class, never constructed."""
    import functools

    import hydra.utils

    built: list[str] = []
    classes = {hydra.utils.get_class(t) for group in CONTROLLERS.values() for t in group.values()}
    for owner in {k for cls in classes for k in cls.__mro__[:-1] if "__init__" in vars(k)}:
        init = vars(owner)["__init__"]

        def counted(self: object, *args: object, _init: object = init, **kwargs: object) -> None:
            built.append(type(self).__name__)
            _init(self, *args, **kwargs)  # type: ignore[operator]

        # with the constructor's signature: the config schema is read from it
        monkeypatch.setattr(owner, "__init__", functools.wraps(init)(counted))
    checkpoint = _policy_folder(tmp_path / "policy")
    cases = [
        ["experiment=full_stack"],  # lqr, critic, transpose, rbfnn, prbfnn
        ["experiment=full_stack", "outer=critic_bank", "outer@baseline_outer=identified",
         "clik=dls", "inner=pd", "inner@baseline_inner=computed_torque"],
        ["experiment=full_stack", "outer=policy", f"outer.checkpoint={checkpoint}",
         "outer@baseline_outer=fixed"],
        ["experiment=press3d", "inner=pd", "inner@baseline_inner=computed_torque"],
        ["experiment=press3d"],  # the per-joint networks on seven joints
    ]  # fmt: skip
    options = {(group, option) for group, names in CONTROLLERS.items() for option in names}
    covered = set()
    for overrides in cases:
        cfg = compose_config(overrides)
        covered |= {
            (g, str(cfg[k].name))
            for k, g in (
                ("outer", "outer"),
                ("clik", "clik"),
                ("baseline_outer", "outer"),
                ("inner", "inner"),
                ("baseline_inner", "inner"),
            )
        }
        validation._validate(cfg)  # the ranges, then the parts' check (check_parts)
        assert built == [], (overrides, built)
    assert covered == options  # every option of every controller group was checked
