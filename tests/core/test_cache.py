"""The spectrum cache: round trips, never trusting a corrupt or foreign file, its location, and
the removal of temporary files a killed write left behind."""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

from wksviewer.core import compute_spectrum
from wksviewer.core.cache import CacheWarning, cache_dir, remove_stale_temporaries
from wksviewer.core.shapes import bumpy_ellipsoid


def test_cache_round_trip_and_corrupt_file_ignored(tmp_path):
    mesh = bumpy_ellipsoid(2)
    first = compute_spectrum(mesh, 10, cache=tmp_path)
    files = list(tmp_path.glob("*.npz"))
    assert len(files) == 1
    again = compute_spectrum(mesh, 10, cache=tmp_path)
    np.testing.assert_array_equal(first.evecs, again.evecs)
    files[0].write_bytes(b"not a zip file at all")
    with pytest.warns(CacheWarning, match=r"ignoring unusable spectrum cache .* \(not an \.npz"):
        rebuilt = compute_spectrum(mesh, 10, cache=tmp_path)
    np.testing.assert_allclose(rebuilt.evals, first.evals)
    with np.load(files[0], allow_pickle=False) as data:  # rewritten with real content
        np.testing.assert_allclose(data["evals"], first.evals)


def test_cache_foreign_file_not_trusted(tmp_path):
    mesh = bumpy_ellipsoid(2)
    other = bumpy_ellipsoid(2, seed=5)
    compute_spectrum(mesh, 10, cache=tmp_path)
    path = next(tmp_path.glob("*.npz"))
    # put another mesh's spectrum under this mesh's key
    foreign = compute_spectrum(other, 10, cache=False)
    np.savez(path, key=np.load(path)["key"], mesh_hash=np.str_(other.hash), evals=foreign.evals,
             evecs=foreign.evecs, mass=foreign.mass, meta=np.str_("{}"))
    with pytest.warns(CacheWarning, match="key mismatch"):
        result = compute_spectrum(mesh, 10, cache=tmp_path)
    np.testing.assert_allclose(result.evals, compute_spectrum(mesh, 10, cache=False).evals)


def test_cache_key_depends_on_k(tmp_path):
    mesh = bumpy_ellipsoid(2)
    compute_spectrum(mesh, 10, cache=tmp_path)
    compute_spectrum(mesh, 12, cache=tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 2


def test_default_cache_dir_follows_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path))
    assert cache_dir() == tmp_path


def test_relative_cache_folder_is_made_absolute_and_relative_xdg_is_refused_aloud(
        tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", "here")
    assert cache_dir() == tmp_path / "here"
    monkeypatch.delenv("WKSVIEWER_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")
    with pytest.warns(CacheWarning, match="XDG_CACHE_HOME=relative/cache is not an absolute"):
        folder = cache_dir()
    assert folder.is_absolute() and "relative" not in str(folder)


def test_stale_temporary_files_are_removed_on_the_next_run(tmp_path):
    """A write killed with SIGKILL leaves its temporary file; an hour later it is debris."""
    stale = tmp_path / ".tmp-0123.npz.abcd"
    fresh = tmp_path / ".tmp-4567.npz.efgh"  # may be a write that is running right now
    for path in (stale, fresh):
        path.write_bytes(b"x" * 1000)
    hour_ago = time.time() - 3700
    os.utime(stale, (hour_ago, hour_ago))
    compute_spectrum(bumpy_ellipsoid(1), 5, cache=tmp_path)
    assert not stale.exists() and fresh.exists()
    assert len(list(tmp_path.glob("*.npz"))) == 1  # the spectrum itself was written
    assert remove_stale_temporaries(tmp_path) == []  # once per folder and process
