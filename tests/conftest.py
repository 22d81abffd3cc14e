from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / "shared"
REAL = SHARED / "data" / "real"


@pytest.fixture
def real_data():
    """The shared real data folder; tests that need it skip where it is absent."""
    if not REAL.exists():
        pytest.skip(f"shared real data not found at {REAL}")
    return REAL
