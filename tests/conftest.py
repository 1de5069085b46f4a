"""Test configuration shared by every level."""

from __future__ import annotations

import os
import tempfile

from hypothesis import HealthCheck, settings

settings.register_profile(
    "default",
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
# CI draws the same examples every run, so that a run's verdict is the commit's
settings.register_profile("ci", parent=settings.get_profile("default"), derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "default")

# An app that reads its settings from the environment keeps its store here, not in the
# user's data folder (the apps the service tests build get a store each).
os.environ.setdefault(
    "AIRSPRING_DATABASE_URL", f"sqlite:///{tempfile.mkdtemp(prefix='airspring-env-')}/store.db"
)
