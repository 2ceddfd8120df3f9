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
    stale = tmp_path / f".tmp-{'0123' * 8}.npz.abcd"
    fresh = tmp_path / f".tmp-{'4567' * 8}.npz.efgh"  # may be a write that is running now
    foreign = tmp_path / ".tmp-notes.txt"  # another program's: never the cache's to remove
    for path in (stale, fresh, foreign):
        path.write_bytes(b"x" * 1000)
    hour_ago = time.time() - 3700
    for path in (stale, foreign):
        os.utime(path, (hour_ago, hour_ago))
    compute_spectrum(bumpy_ellipsoid(1), 5, cache=tmp_path)
    assert not stale.exists() and fresh.exists() and foreign.exists()
    assert len(list(tmp_path.glob("*.npz"))) == 1  # the spectrum itself was written
    assert remove_stale_temporaries(tmp_path) == []  # once per folder and process


# ---------------------------------------------------------------------- size, cap and clear

from wksviewer.core.cache import (DEFAULT_LIMIT, LIMIT_ENV, cache_files, cache_usage,  # noqa: E402
                                  clear_cache, format_size, parse_size, prune, size_limit)
from wksviewer.core.signatures import wks_filters  # noqa: E402

OWN = "0123456789abcdef0123456789abcdef.npz"


def test_eigenvectors_are_stored_as_float32_and_keep_the_numbers(tmp_path):
    """Half the bytes on disk; the run that computes and the run that reads give the same φ;
    against float64 φ (no cache) the WKS and its identity Σ_x M_xx WKS(x, e) = 1 hold to
    1e-6 (measured 2e-7 and 1e-7 here; benchmarks/bench_cache_precision.py for k = 300)."""
    mesh = bumpy_ellipsoid(3)
    first = compute_spectrum(mesh, 40, cache=tmp_path)
    again = compute_spectrum(mesh, 40, cache=tmp_path)
    exact = compute_spectrum(mesh, 40, cache=False)
    (path,) = tmp_path.glob("*.npz")
    with np.load(path, allow_pickle=False) as data:
        assert data["evecs"].dtype == np.float32 and data["evals"].dtype == np.float64
    assert again.evecs.dtype == np.float64
    np.testing.assert_array_equal(first.evecs, again.evecs)
    np.testing.assert_array_equal(first.evals, exact.evals)
    assert np.abs(first.evecs - exact.evecs).max() <= 1e-6 * np.abs(exact.evecs).max()
    from wksviewer.core import compute_descriptors

    grid = compute_descriptors([exact]).grid
    wks64 = exact.evecs ** 2 @ wks_filters(exact.evals, grid)
    wks32 = again.evecs ** 2 @ wks_filters(again.evals, grid)
    assert np.abs(wks32 - wks64).max() <= 1e-6 * np.abs(wks64).max()
    np.testing.assert_allclose(again.mass @ wks32, 1.0, atol=1e-6)


def _own_files(folder, sizes, start=1_000_000.0):
    """Files named as the cache names its spectra, of the given sizes, used in that order."""
    paths = []
    for i, size in enumerate(sizes):
        path = folder / f"{i:032x}.npz"
        path.write_bytes(b"x" * size)
        os.utime(path, (start + i, start + i))
        paths.append(path)
    return paths


def test_prune_removes_the_least_recently_used_until_under_the_cap(tmp_path):
    paths = _own_files(tmp_path, [100, 200, 300, 400])
    os.utime(paths[0], (2_000_000, 2_000_000))  # the oldest was just read again
    removed = prune(tmp_path, 750, keep=[paths[3]])
    assert removed == [paths[1], paths[2]]  # 1000 → 800 → 500 bytes
    assert [p for p, _, _ in cache_files(tmp_path)] == [paths[3], paths[0]]
    assert prune(tmp_path, None) == []  # no cap
    assert prune(tmp_path, 0, keep=[paths[3]]) == [paths[0]]  # the kept file stays even then
    assert paths[3].exists()


def test_clear_and_prune_never_touch_what_is_not_the_caches_own(tmp_path):
    """A user may point WKSVIEWER_CACHE_DIR at a folder that holds other things."""
    own = _own_files(tmp_path, [10, 20])
    outside = tmp_path.parent / f"{tmp_path.name}-outside"
    outside.mkdir()
    target = outside / "precious.npz"
    target.write_bytes(b"y" * 50)
    foreign = {
        "notes.txt": b"mine", "spectrum.npz": b"not a cache name",
        "0123456789ABCDEF0123456789ABCDEF.npz": b"upper case: not a name the cache makes",
        OWN + ".bak": b"a copy", "0123456789abcdef.npz": b"too short",
    }
    for name, data in foreign.items():
        (tmp_path / name).write_bytes(data)
    (tmp_path / "fedcba9876543210fedcba9876543210.npz").mkdir()  # a folder with a cache name
    link = tmp_path / "ffffffffffffffffffffffffffffffff.npz"
    link.symlink_to(target)  # a link with a cache name: the file it points at is not ours
    usage = cache_usage(tmp_path)
    assert (usage.n_files, usage.n_bytes) == (2, 30)
    assert len(usage.foreign) == len(foreign) + 2
    assert "2 spectra, 30 bytes in" in usage.describe()
    assert prune(tmp_path, 0) == own
    _own_files(tmp_path, [10])
    assert clear_cache(tmp_path) == [own[0]]
    for name, data in foreign.items():
        assert (tmp_path / name).read_bytes() == data
    assert link.is_symlink() and target.read_bytes() == b"y" * 50
    assert (tmp_path / "fedcba9876543210fedcba9876543210.npz").is_dir()
    assert cache_usage(tmp_path).n_files == 0
    assert cache_usage(tmp_path / "missing").n_files == 0  # a cache never written is empty


def test_a_corrupt_spectrum_is_cleared_like_the_others(tmp_path):
    """A file with a cache name that is no archive is the cache's own debris: clear removes it."""
    (tmp_path / OWN).write_bytes(b"truncated")
    assert clear_cache(tmp_path) == [tmp_path / OWN]


def test_the_default_cache_is_capped_after_each_write(tmp_path, monkeypatch):
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path))
    meshes = [bumpy_ellipsoid(2, seed=s) for s in range(3)]
    compute_spectrum(meshes[0], 10)
    one = cache_usage().n_bytes
    monkeypatch.setenv(LIMIT_ENV, str(int(2.5 * one)))
    compute_spectrum(meshes[1], 10)
    first, second = (p for p, _, _ in cache_files())
    os.utime(first, (1_000_000, 1_000_000))
    os.utime(second, (1_000_001, 1_000_001))
    compute_spectrum(meshes[0], 10)  # read: now the most recently used
    compute_spectrum(meshes[2], 10)  # the third does not fit: the least recently used goes
    names = {p.name for p, _, _ in cache_files()}
    assert len(names) == 2 and first.name in names and second.name not in names
    # an explicitly given folder is the caller's: never capped
    monkeypatch.setenv(LIMIT_ENV, "1")
    other = tmp_path / "given"
    for mesh in meshes:
        compute_spectrum(mesh, 10, cache=other)
    assert cache_usage(other).n_files == 3


def test_sizes_are_read_and_written_in_the_same_units(monkeypatch):
    assert parse_size("2G") == 2 * 1024 ** 3 == parse_size("2 GiB") == parse_size("2gb")
    assert parse_size("500M") == 500 * 1024 ** 2
    assert parse_size("1.5k") == 1536 and parse_size("123") == 123
    assert parse_size("none") is None and parse_size("Unlimited") is None
    for bad in ("", "-1G", "2 parsecs", "G"):
        with pytest.raises(ValueError, match="is not a size"):
            parse_size(bad)
    assert format_size(950 * 1024 ** 2) == "950 MB"
    assert format_size(2 * 1024 ** 3) == "2 GB" and format_size(12) == "12 bytes"
    assert parse_size(format_size(3 * 1024 ** 2).replace(" ", "")) == 3 * 1024 ** 2
    monkeypatch.delenv(LIMIT_ENV, raising=False)
    assert size_limit() == DEFAULT_LIMIT
    monkeypatch.setenv(LIMIT_ENV, "none")
    assert size_limit() is None
    monkeypatch.setenv(LIMIT_ENV, "lots")
    with pytest.warns(CacheWarning, match="WKSVIEWER_CACHE_LIMIT: 'lots' is not a size"):
        assert size_limit() == DEFAULT_LIMIT


def test_a_cached_spectrum_keeps_the_eigenvalue_after_its_last_and_one_without_it_reads(
        tmp_path):
    """The cache keeps the eigenvalue after the last one (it tells a k that cuts a repeated
    eigenvalue at its first member); a file written before it was kept still reads."""
    import json

    from wksviewer.core.cache import read_spectrum

    mesh = bumpy_ellipsoid(2)
    first = compute_spectrum(mesh, 10, cache=tmp_path)
    path = next(tmp_path.glob("*.npz"))
    fields = read_spectrum(path, path.stem, mesh.hash, mesh.n_vertices)
    reference = compute_spectrum(mesh, 11, cache=False)
    np.testing.assert_allclose(fields["next_eval"], reference.evals[10], rtol=1e-8)
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    meta = json.loads(str(arrays["meta"]))
    del meta["next_eval"]  # as written before
    arrays["meta"] = np.str_(json.dumps(meta))
    np.savez(path, **arrays)
    assert read_spectrum(path, path.stem, mesh.hash, mesh.n_vertices)["next_eval"] is None
    again = compute_spectrum(mesh, 10, cache=tmp_path)
    np.testing.assert_array_equal(again.evals, first.evals)
