"""Test-suite settings.

Hypothesis draws its examples from a fixed seed by default (``derandomize``), so that the suite,
and CI with it, passes or fails the same way on every run; ``HYPOTHESIS_PROFILE=explore pytest``
draws fresh random examples (and more of them) to look for new counterexamples.

JAX (the ``rl`` extra's backend) compiles every jitted function of a new agent again, even where
an earlier agent of the same shapes compiled the same program: a short training is mostly
compilation. The tests share JAX's persistent compilation cache, one folder for the session's
processes (the xdist workers and the command-line runs they start inherit it), made here unless
``JAX_COMPILATION_CACHE_DIR`` names one, and removed at the end. A cached program is the one the
compiler made for the same program text, so the results are the same (tests/test_train_rl.py
compares a run's policy with a run of the same seed whose programs came from the cache).

The longest tests (10-30 s each on an idle 2-core machine) run first: pytest-xdist's worksteal
hands each worker a contiguous share of the collection and a worker that is done takes from the
others' remaining tests, so with the long ones at the start the last tests are short ones and no
core waits for a long test at the end. The order changes nothing else: every test is still run.
"""

from __future__ import annotations

import atexit
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Iterator

import pytest
from hypothesis import settings

settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=200)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

if "JAX_COMPILATION_CACHE_DIR" not in os.environ:
    _jax_cache = tempfile.mkdtemp(prefix="admittance-bench-tests-jax-")
    os.environ["JAX_COMPILATION_CACHE_DIR"] = _jax_cache
    atexit.register(shutil.rmtree, _jax_cache, ignore_errors=True)
# every program, however quick to compile (the default caches those of 1 s and more only)
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0")

# node-id prefixes of the longest tests, longest first (pytest --durations=30 lists them)
LONG_FIRST = (
    "tests/test_train_rl.py::test_a_short_sac_run",
    "tests/test_train_rl.py::test_sac_the_same_seed",
    "tests/test_train_rl.py::test_ppo_the_same_seed",
    "tests/test_suite_gymnasium.py::test_gymnasium_checker_passes_twice_headless",
    "tests/test_launchers.py::test_joblib_multirun_finishes",
    "tests/test_launchers.py::test_submitit_local_multirun_finishes",
    "tests/test_reliability.py::test_a_bad_value_of_any_key",
    "tests/test_reliability.py::test_a_sigterm_in_a_submitit_local_sweep",
    "tests/test_reliability.py::test_a_hard_killed_run",
    "tests/test_batched.py::test_batched_launcher_writes_each_job",
    "tests/test_per_joint.py::test_one_joint_gives_the_shared_networks_estimate_to_the_bit",
    "tests/test_outer_policy.py::test_a_bad_checkpoint_is_one_line_and_exit_2",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The tests of LONG_FIRST first, in its order; the others after them, in their order."""

    def rank(item: pytest.Item) -> int:
        return next(
            (i for i, p in enumerate(LONG_FIRST) if item.nodeid.startswith(p)), len(LONG_FIRST)
        )

    items.sort(key=rank)  # stable: the collection's order within a rank


@pytest.fixture
def in_process_cli(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> Iterator:
    """``admittance-bench ARGS`` in this process: returns (exit code, stderr)."""
    from admittance_bench import cli

    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)

    def call(*args: str) -> tuple[int, str]:
        monkeypatch.setattr(sys, "argv", ["admittance-bench", *args])
        capsys.readouterr()
        try:
            cli.main()
            code = 0
        except SystemExit as exit_:
            code = int(exit_.code or 0)
        finally:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        return code, capsys.readouterr().err

    yield call
    for sig, handler in handlers.items():
        signal.signal(sig, handler)
