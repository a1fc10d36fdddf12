"""Shared pytest setup: hypothesis profiles.

Profiles
--------
ci
    Few examples, no deadline (shared 2-core runners have noisy timing) and
    ``derandomize=True`` so a CI run is reproducible.
dev
    More examples, random, for local exploration.

Select one with ``HYPOTHESIS_PROFILE=ci|dev``; without it the profile is ``ci`` when the
environment variable ``CI`` is set and ``dev`` otherwise.
"""
import os

try:
    from hypothesis import HealthCheck, settings
except ImportError:  # hypothesis is a test extra; tests that need it importorskip it
    settings = None

if settings is not None:
    settings.register_profile("ci", max_examples=25, deadline=None, derandomize=True,
                              suppress_health_check=[HealthCheck.too_slow])
    settings.register_profile("dev", max_examples=200, deadline=None)
    _default = "ci" if os.environ.get("CI") else "dev"
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", _default))
