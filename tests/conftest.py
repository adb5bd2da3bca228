"""Shared test fixtures: the real data beside the checkout, seeded generators."""

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """../shared/data; a test that needs it fails (never skips) when it is missing."""
    assert SHARED_DATA.is_dir(), f"real data folder missing: {SHARED_DATA}"
    return SHARED_DATA


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)

from hypothesis import settings  # noqa: E402

# Seed every random thing: hypothesis draws the same examples on every run and machine.
settings.register_profile("seacam", derandomize=True, deadline=None)
settings.load_profile("seacam")
