"""One command-line run validates its config once and builds the critic once (the check before
Hydra checks its parameters through the class, without building it)."""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

import pytest

from admittance_bench import cli
from admittance_bench.config import validate as validation
from admittance_bench.control.outer import CriticController


def test_one_cli_run_validates_once_and_builds_the_critic_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    counts = {"validated": 0, "critic": 0, "critic_checked": 0}
    checks, init = validation._validate, CriticController.__init__
    parameters = CriticController.check_parameters.__func__  # type: ignore[attr-defined]

    def counted_checks(cfg: object) -> None:
        counts["validated"] += 1
        checks(cfg)  # type: ignore[arg-type]

    def counted_init(self: CriticController, *args: object, **kwargs: object) -> None:
        counts["critic"] += 1
        init(self, *args, **kwargs)  # type: ignore[arg-type]

    def counted_parameters(cls: type, **params: object) -> object:
        counts["critic_checked"] += 1
        return parameters(cls, **params)

    monkeypatch.setattr(validation, "_VALIDATED", set())
    monkeypatch.setattr(validation, "_validate", counted_checks)
    # with the constructor's signature: the config schema is read from it
    monkeypatch.setattr(CriticController, "__init__", functools.wraps(init)(counted_init))
    monkeypatch.setattr(CriticController, "check_parameters", classmethod(counted_parameters))
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    argv = ["experiment=admittance", "outer=critic", "recorder=off",
            "experiment.admittance.duration_s=2", "experiment.admittance.eval_start_s=1",
            f"hydra.run.dir={tmp_path / 'run'}"]  # fmt: skip
    monkeypatch.setattr(sys, "argv", ["admittance-bench", *argv])
    try:
        cli.main()
    finally:
        os.environ.pop("HYDRA_FULL_ERROR", None)
    assert (tmp_path / "run" / "metrics.json").is_file()
    assert counts["validated"] == 1
    # the check before the run validates its parameters through the class (no instance); the run
    # builds it once, and its constructor applies the same check
    assert counts["critic"] == 1
    assert counts["critic_checked"] == 2
