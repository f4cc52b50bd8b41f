"""Test-suite settings.

Hypothesis draws its examples from a fixed seed by default (``derandomize``), so that the suite,
and CI with it, passes or fails the same way on every run; ``HYPOTHESIS_PROFILE=explore pytest``
draws fresh random examples (and more of them) to look for new counterexamples.
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=200)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
