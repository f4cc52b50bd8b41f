"""The command's conventions: ``python -m admittance_bench`` is the CLI, ``--help`` a short usage
block (Hydra's help template) with the full config behind ``--cfg job``, every ``--help`` names
its command and describes every option; messages for lists and groups show an example."""

from __future__ import annotations

import subprocess
import sys

import pytest

from admittance_bench.report import cli as report_cli


def _module(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "admittance_bench", *args], capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip


def test_python_m_admittance_bench_help_is_a_short_usage_block() -> None:
    done = _module("--help")
    assert done.returncode == 0, done.stderr
    text = done.stdout
    assert text.startswith("admittance-bench: ") and "Usage: admittance-bench" in text
    examples = text.split("Examples:\n")[1].split("\n\n")[0].splitlines()
    assert len(examples) == 5 and all(e.strip().startswith("admittance-bench") for e in examples)
    assert "Outputs: " in text and "metrics.json" in text and "--cfg job" in text
    assert "experiment: admittance, benchmark, full_stack, paper" in text
    assert len(text.splitlines()) < 60  # not the whole config
    assert "forgetting:" not in text


def test_the_full_config_stays_behind_cfg_job() -> None:
    done = _module("experiment=admittance", "outer.forgetting=0.9", "--cfg", "job")
    assert done.returncode == 0, done.stderr
    assert "forgetting: 0.9" in done.stdout and "admittance:" in done.stdout


def test_report_help_names_its_command_and_describes_every_option() -> None:
    parser = report_cli._parser()
    text = parser.format_help()
    assert text.startswith(f"usage: {report_cli.PROG} ")
    for action in parser._actions:
        assert action.help and len(action.help) > 10, action.dest
        assert " ".join(action.help.split()[:3]) in " ".join(text.split()), action.dest


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["sensor.bias_N=0.2"], "sensor.bias_N=0.2 is invalid: allowed is a list of 3 numbers in "
         "brackets, e.g. sensor.bias_N=[0.0,0.0,0.0] (its default)"),
        (["sensor.bias_N=abc"], "allowed is a list of 3 numbers in brackets"),
        (["sensor.bias_N={a:1}"], "sensor.bias_N={a:1} is invalid: allowed is a list of 3"),
        (["experiment.full_stack=1"], "experiment.full_stack=1 is invalid: allowed is a group of "
         "keys (duration_s, eval_start_s, "),
        (["sensor=3"], "sensor=3 is invalid: sensor is a config group; allowed is one of "
         "['ideal', 'wrist_ft'] (its keys are set one at a time, e.g. sensor.KEY=VALUE)"),
    ],
)  # fmt: skip
def test_a_structured_value_says_its_shape_and_shows_an_example(
    overrides: list[str], expected: str
) -> None:
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from admittance_bench.config.schema import register_schemas
    from admittance_bench.errors import ConfigError
    from admittance_bench.launch import preflight

    register_schemas()
    with pytest.raises((ConfigError, HydraException, OmegaConfBaseException)) as err:
        preflight.check_command_line(overrides)
    line = (
        str(err.value)
        if isinstance(err.value, ConfigError)
        else preflight.one_line(err.value, overrides)
    )
    assert expected in line and "\n" not in line, line
    if "e.g. " in line:  # the example itself is accepted
        example = line.split("e.g. ")[1].split(" (")[0]
        if "KEY" not in example:
            assert preflight.check_command_line([example]) == 1
