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


def _instances_root() -> Path:
    """``../shared/instances`` beside the checkout, or beside the ``wt/`` folder of a worktree."""
    here = Path(__file__).resolve()
    for up in here.parents[2:4]:
        if (up / "shared" / "instances").is_dir():
            return up / "shared" / "instances"
    return here.parents[2] / "shared" / "instances"


def shared_instance(folder: str, name: str) -> Path:
    """Path of ``../shared/instances/<folder>/<name>``; skips the test when it is absent."""
    p = _instances_root() / folder / name
    if not p.exists():
        pytest.skip(f"{p} not available (needs ../shared)")
    return p


def shared_folder(folder: str) -> Path:
    """The folder ``../shared/instances/<folder>`` (it may not exist: see shared_instance)."""
    return _instances_root() / folder
