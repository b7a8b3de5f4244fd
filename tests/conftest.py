"""Test-suite set-up.

``benchmarks/`` goes on ``sys.path`` so that the tests can use the plain
reference simulator (``reference_sim``) as an independent truth; shared
helpers live in ``_support.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

# Simulations are fast once compiled, but the first example of a test may
# load the numba cache: no per-example deadline.
settings.register_profile(
    "emva", deadline=None, suppress_health_check=[HealthCheck.too_slow], print_blob=True)
settings.load_profile("emva")
