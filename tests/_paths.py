"""Where the shared benchmark data lives (beside the checkout, never copied into it)."""

from __future__ import annotations

from pathlib import Path

import pytest

SOLOMON = Path(__file__).resolve().parents[2] / "shared" / "instances" / "solomon"


def solomon(name: str) -> Path:
    """Path of a Solomon file; skips the test when ``../shared`` is absent."""
    p = SOLOMON / name
    if not p.exists():
        pytest.skip(f"{p} not available (needs ../shared)")
    return p
