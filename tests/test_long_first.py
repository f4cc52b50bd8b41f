"""The order the suite runs in (tests/conftest.py): the longest tests first, all of them named."""

from __future__ import annotations

import pytest
from conftest import LONG_FIRST


def test_every_long_first_entry_names_a_collected_test_and_they_run_first(
    request: pytest.FixtureRequest,
) -> None:
    """Where the entry's file is collected (the whole suite, as CI runs it), the entry names a
    test of it (a renamed test would silently lose its place), and the named tests come first."""
    ids = [item.nodeid for item in request.session.items]
    files = {i.split("::")[0] for i in ids}
    for prefix in LONG_FIRST:
        if prefix.split("::")[0] in files:
            assert any(i.startswith(prefix) for i in ids), prefix
    first = [i.startswith(LONG_FIRST) for i in ids]
    assert first == sorted(first, reverse=True)  # every named test before every other one
