"""Shared fixtures: where ../shared lives, and skipping cleanly when it does not."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: ../shared beside the checkout (specs, reference outputs, public OpenDRIVE files).
SHARED = REPO.parent / "shared"
SHARED_XODR = SHARED / "data" / "xodr"
REFERENCE_XODR = SHARED / "reference" / "xodr"
REFERENCE_PDAL = SHARED / "reference" / "pdal"
SAMPLE_DATA = REPO / "sample_data"


def shared_xodr_files() -> list[Path]:
    """The public OpenDRIVE files of ../shared (empty when ../shared is absent)."""
    return sorted(SHARED_XODR.glob("*.xodr")) if SHARED_XODR.is_dir() else []


@pytest.fixture
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip(f"{SHARED} is absent")
    return SHARED
