import os
from pathlib import Path

import pytest
from hypothesis import settings

# The suite is deterministic: hypothesis draws the same examples on every run (CI included);
# HYPOTHESIS_PROFILE=explore draws new ones, to hunt for failures.
settings.register_profile("kinecal", derandomize=True, deadline=None, database=None)
settings.register_profile("explore", deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "kinecal"))

SHARED = Path(__file__).resolve().parents[2] / "shared"
REAL = SHARED / "data" / "real"


@pytest.fixture
def real_data():
    """The shared real data folder; tests that need it skip where it is absent."""
    if not REAL.exists():
        pytest.skip(f"shared real data not found at {REAL}")
    return REAL
