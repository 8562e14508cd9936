"""The hypothesis profiles of the suite, chosen by ``CORNERLOP_HYPOTHESIS`` (default ``cornerlop``).

- ``cornerlop``: the same examples on every run (``derandomize=True``), the counts each test
  sets: CI's profile, quick and reproducible.
- ``long``: fresh random examples on every run, ``LONG_FACTOR`` times as many, for a long
  hunt on a spare machine: ``CORNERLOP_HYPOTHESIS=long pytest -q`` (one file or ``-k`` for less)
  (a failure prints the ``@reproduce_failure`` blob to replay it).

Tests write ``@settings(max_examples=examples(n))`` so that one variable scales them all.
"""

import os

from hypothesis import HealthCheck, settings

LONG_FACTOR = 20

settings.register_profile("cornerlop", derandomize=True, deadline=None)
settings.register_profile("long", derandomize=False, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])

PROFILE = os.environ.get("CORNERLOP_HYPOTHESIS", "cornerlop")
if PROFILE not in ("cornerlop", "long"):
    raise ValueError(f"CORNERLOP_HYPOTHESIS={PROFILE!r}: the profiles are 'cornerlop' and 'long'")
settings.load_profile(PROFILE)


def examples(n: int) -> int:
    """The number of examples for a test that asks for ``n`` under the default profile."""
    return n * LONG_FACTOR if PROFILE == "long" else n
