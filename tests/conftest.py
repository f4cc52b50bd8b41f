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
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile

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
