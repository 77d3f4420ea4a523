"""Shared test fixtures: where the reference material lives."""

from __future__ import annotations

import os
from pathlib import Path

import pytest


def shared_dir() -> Path:
    """The project's ``shared/`` folder (the repository's sibling, or ``$MISC3D_SHARED``)."""
    env = os.environ.get("MISC3D_SHARED")
    p = Path(env) if env else Path(__file__).resolve().parents[2] / "shared"
    if not (p / "reference").is_dir():
        raise RuntimeError(
            f"reference material not found at {p}; set MISC3D_SHARED to the shared/ folder"
        )
    return p


SHARED = shared_dir()
REFERENCE = SHARED / "reference"


@pytest.fixture(scope="session")
def reference() -> Path:
    """``shared/reference``."""
    return REFERENCE
