"""Fixtures of the command-line tests: one real Dask cluster for the session."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def cluster(tmp_path_factory):
    """``dask scheduler`` and two ``dask worker`` processes on localhost (tests/cli/cluster.py)."""
    pytest.importorskip("distributed")
    from .cluster import Cluster

    running = Cluster(tmp_path_factory.mktemp("dask"))
    yield running
    running.close()
