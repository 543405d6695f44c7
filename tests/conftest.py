"""Shared fixtures and paths for the test suite."""

from pathlib import Path

import pytest
from hypothesis import settings

# Tests assert behaviour, never time: Hypothesis's 200 ms deadline per example failed a property
# test on a machine busy with training (404 ms).
settings.register_profile("guidewalk", deadline=None)
settings.load_profile("guidewalk")

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
MIMO_ASSETS = SHARED / "mimo"


@pytest.fixture(scope="session")
def mimo_assets() -> Path:
    if not (MIMO_ASSETS / "mimo" / "MIMo_model.xml").exists():
        pytest.skip(f"MIMo assets not found at {MIMO_ASSETS}")
    return MIMO_ASSETS
