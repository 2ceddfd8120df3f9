"""Shared fixtures: a private spectrum cache for the whole run, and the shared data folder."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# beside the checkout; a worktree one level further down (…/wt/NAME) finds the same folder
DATA = next((folder / "shared" / "data" for folder in (ROOT.parent, ROOT.parent.parent)
             if (folder / "shared" / "data").is_dir()), ROOT.parent / "shared" / "data")


@pytest.fixture(scope="session", autouse=True)
def _private_cache(tmp_path_factory):
    """Tests never read or fill the user's real spectrum cache."""
    folder = tmp_path_factory.mktemp("spectrum-cache")
    old = os.environ.get("WKSVIEWER_CACHE_DIR")
    os.environ["WKSVIEWER_CACHE_DIR"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("WKSVIEWER_CACHE_DIR", None)
    else:
        os.environ["WKSVIEWER_CACHE_DIR"] = old


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data``; tests that use it skip with a message where it is absent."""
    if not DATA.is_dir():
        pytest.skip(f"{DATA} is absent: the research meshes are not beside this checkout")
    return DATA
