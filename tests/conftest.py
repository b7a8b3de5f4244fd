"""Test-suite set-up.

``benchmarks/`` goes on ``sys.path`` so that the tests can use the plain
reference simulator (``reference_sim``) as an independent truth; shared
helpers live in ``_support.py``.
"""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

# Simulations are fast once compiled, but the first example of a test may
# load the numba cache: no per-example deadline.
settings.register_profile(
    "emva", deadline=None, suppress_health_check=[HealthCheck.too_slow], print_blob=True)
settings.load_profile("emva")


@pytest.fixture(autouse=True)
def _sigint_untouched():
    """No test may leave SIGINT changed: an ignored SIGINT is inherited by the
    subprocesses of later tests, which then cannot be interrupted (this
    happened once through ``cli.main``'s interrupt path)."""
    before = signal.getsignal(signal.SIGINT)
    yield
    after = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, before)
    assert after == before, f"SIGINT handler left changed: {after!r}"
