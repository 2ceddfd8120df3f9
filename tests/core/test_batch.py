"""Data sets: finding meshes, the set's grid, grid.npz, the manifest, the per-mesh jobs."""

from __future__ import annotations

import os

import numpy as np
import pytest

from wksviewer.core import compute_descriptors, compute_spectrum, energy_grid, time_grid, wks
from wksviewer.core.batch import (BatchSettings, ManifestRow, check_kinds, descriptor_job,
                                  output_paths, outputs_valid, read_grid, read_manifest,
                                  set_grids, spectrum_job, write_grid, write_manifest)
from wksviewer.core.dataset import DatasetError, find_meshes
from wksviewer.core.meshio import write_mesh
from wksviewer.core.shapes import bumpy_ellipsoid
from wksviewer.core.signatures import TimeGrid

K = 30


@pytest.fixture(scope="module")
def meshes():
    return [bumpy_ellipsoid(2, seed=seed) for seed in range(4)]


@pytest.fixture(scope="module")
def spectra(meshes):
    return [compute_spectrum(m, K, cache=False) for m in meshes]


def test_find_meshes_folders_files_globs_named_from_the_common_folder(tmp_path, meshes):
    (tmp_path / "set" / "deep" / "deeper").mkdir(parents=True)
    (tmp_path / "set" / ".hidden").mkdir()
    write_mesh(tmp_path / "set" / "a.obj", meshes[0])
    write_mesh(tmp_path / "set" / "deep" / "b.ply", meshes[1])
    write_mesh(tmp_path / "set" / "deep" / "deeper" / "c.off", meshes[2])
    write_mesh(tmp_path / "set" / ".hidden" / "x.obj", meshes[3])  # skipped
    (tmp_path / "set" / "notes.txt").write_text("not a mesh")
    other = tmp_path / "other"
    other.mkdir()
    write_mesh(other / "d.obj", meshes[3])

    found = find_meshes([tmp_path / "set"])
    assert [e.relative for e in found] == ["a.obj", "deep/b.ply", "deep/deeper/c.off"]
    assert {e.root for e in found} == {tmp_path / "set"}
    assert all(e.path.is_absolute() and e.path.is_file() for e in found)

    # a folder and a file elsewhere: named from their common folder; the same file twice once
    found = find_meshes([tmp_path / "set", other / "d.obj", tmp_path / "set" / "a.obj"])
    assert [e.relative for e in found] == ["other/d.obj", "set/a.obj", "set/deep/b.ply",
                                           "set/deep/deeper/c.off"]
    found = find_meshes([str(tmp_path / "set" / "**" / "*.o*")])
    assert [e.relative for e in found] == ["a.obj", "deep/deeper/c.off"]


def test_find_meshes_says_what_is_wrong(tmp_path):
    with pytest.raises(DatasetError, match="nothing.obj: no such file or folder"):
        find_meshes([tmp_path / "nothing.obj"])
    with pytest.raises(DatasetError, match=r"\*\.ply: matches no mesh file"):
        find_meshes([str(tmp_path / "*.ply")])
    (tmp_path / "empty").mkdir()
    with pytest.raises(DatasetError, match="no mesh files"):
        find_meshes([tmp_path / "empty"])


def test_the_set_grid_from_eigenvalue_bounds_is_the_grid_of_all_spectra(spectra):
    settings = BatchSettings(k=K, n_energies=60, sigma_steps=5.0, margin=1.5)
    grid = set_grids([(s.evals[0], s.evals[-1]) for s in spectra], settings)
    expected = energy_grid(*spectra, n_energies=60, sigma_steps=5.0, margin=1.5)
    np.testing.assert_array_equal(grid.energy.energies, expected.energies)
    assert (grid.energy.sigma, grid.energy.delta, grid.energy.margin) == \
        (expected.sigma, expected.delta, 1.5)
    np.testing.assert_array_equal(grid.time.times, time_grid(*spectra, n_times=60).times)
    # the whole set's range: inside every spectrum's, and as wide as the tightest allows
    assert grid.energy.log_e1 == np.log(max(s.evals[0] for s in spectra))
    assert grid.energy.log_en == np.log(min(s.evals[-1] for s in spectra))
    # a pair on the set's grid is in general not on the pair's own grid
    pair = energy_grid(spectra[0], spectra[1], n_energies=60, sigma_steps=5.0, margin=1.5)
    assert not np.array_equal(pair.energies, grid.energy.energies)


def test_compute_descriptors_on_a_given_grid(spectra):
    grid = set_grids([(s.evals[0], s.evals[-1]) for s in spectra], BatchSettings(k=K))
    d = compute_descriptors([spectra[0]], "wks", grid=grid.energy)
    np.testing.assert_array_equal(d.values[0], wks(spectra[0], grid.energy))
    assert d.grid is grid.energy
    h = compute_descriptors([spectra[0]], "shks", grid=grid.time)
    assert h.grid is grid.time and h.values[0].shape == (spectra[0].n_vertices, 100)
    with pytest.raises(ValueError, match="needs a TimeGrid"):
        compute_descriptors([spectra[0]], "hks", grid=grid.energy)
    with pytest.raises(ValueError, match="needs an EnergyGrid"):
        compute_descriptors([spectra[0]], "wks", grid=TimeGrid(np.ones(3)))


def test_grid_file_round_trip_and_bad_files(tmp_path, spectra):
    settings = BatchSettings(k=K, kinds=("wks", "hks"), margin=0.0, laplacian="cotan")
    grid = set_grids([(s.evals[0], s.evals[-1]) for s in spectra], settings, "/data/set")
    path = tmp_path / "grid.npz"
    write_grid(path, grid)
    back = read_grid(path)
    assert back.same_as(grid) and back.settings == settings and back.meshes == 4
    assert back.root == "/data/set"
    for name in ("sigma", "delta", "log_e1", "log_en", "sigma_steps", "margin"):
        assert getattr(back.energy, name) == getattr(grid.energy, name), name
    assert back.energy.log_e1 == grid.energy.log_e1 and back.energy.e_max == grid.energy.e_max
    assert not back.same_as(set_grids([(s.evals[0], s.evals[-1]) for s in spectra[:2]],
                                      settings))
    assert [p.name for p in tmp_path.iterdir()] == ["grid.npz"]  # no temporary left
    junk = tmp_path / "junk.npz"
    np.savez(junk, energies=np.arange(3.0))
    with pytest.raises(DatasetError, match="junk.npz: not a batch grid file"):
        read_grid(junk)
    with pytest.raises(DatasetError, match="missing.npz: no such file"):
        read_grid(tmp_path / "missing.npz")


def test_manifest_round_trip_keeps_floats_exactly(tmp_path):
    rows = [ManifestRow("a/b.obj", "ff" * 32, 642, 1, 0.1 + 0.2, 1 / 3, "dense", 1.25, "ok",
                        "", "ab" * 32),
            ManifestRow("c, with comma.ply", seconds=0.5, status="failed",
                        error='c.ply: a face uses vertex "9"')]
    path = tmp_path / "manifest.csv"
    write_manifest(path, rows)
    back = read_manifest(path)
    assert list(back) == ["a/b.obj", "c, with comma.ply"]
    assert back["a/b.obj"] == rows[0]
    failed = back["c, with comma.ply"]
    assert failed.error == rows[1].error and np.isnan(failed.lambda_1) and not failed.ok
    assert read_manifest(tmp_path / "absent.csv") == {}
    (tmp_path / "bad.csv").write_text("file,hash\nx,y\n")
    with pytest.raises(DatasetError, match="bad.csv: not a batch manifest"):
        read_manifest(tmp_path / "bad.csv")


def test_jobs_write_the_descriptors_file_and_fail_as_one_row(tmp_path, meshes, spectra):
    cache = tmp_path / "cache"
    settings = BatchSettings(k=K, kinds=("wks", "hks"))
    write_mesh(tmp_path / "m.ply", meshes[0])
    row = spectrum_job(str(tmp_path / "m.ply"), "m.ply", settings, str(cache))
    assert row.status == "pending" and row.hash == meshes[0].hash and row.vertices == 162
    assert row.bounds == (spectra[0].evals[0], spectra[0].evals[-1])
    assert len(list(cache.glob("*.npz"))) == 1  # the spectrum went to the cache

    grid = set_grids([(s.evals[0], s.evals[-1]) for s in spectra], settings)
    outputs = output_paths(tmp_path / "out", "m.ply", settings.kinds)
    assert sorted(p.name for p in outputs.values()) == ["m.ply.hks.npz", "m.ply.wks.npz"]
    done = descriptor_job(str(tmp_path / "m.ply"), row, grid, outputs, str(cache))
    assert done.ok, done.error
    with np.load(outputs["wks"]) as data:
        # the job's φ went through the cache, which stores it as float32 (relative 1e-7)
        np.testing.assert_allclose(data["A"], wks(spectra[0], grid.energy), rtol=1e-6,
                                   atol=1e-14)
        np.testing.assert_array_equal(data["energies"], grid.energy.energies)
        assert str(data["kind"]) == "wks" and data["evals_A"].shape == (K,)
    assert outputs_valid(outputs, grid, 162)
    assert not outputs_valid(outputs, grid, 163)
    other = set_grids([(s.evals[0], s.evals[-1]) for s in spectra[:2]], settings)
    assert not outputs_valid(outputs, other, 162)
    outputs["hks"].write_bytes(outputs["hks"].read_bytes()[:100])  # truncated
    assert not outputs_valid(outputs, grid, 162)

    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    failed = spectrum_job(str(bad), "bad.obj", settings, str(cache))
    assert failed.status == "failed" and failed.error.startswith(f"{bad}: line 2: vertex index 3")
    assert "\n" not in failed.error
    # the file changed between the phases: its descriptors are refused, not mixed up
    write_mesh(tmp_path / "m.ply", meshes[1])
    changed = descriptor_job(str(tmp_path / "m.ply"), row, grid, outputs, str(cache))
    assert changed.status == "failed" and "changed since its spectrum" in changed.error


def test_check_kinds():
    assert check_kinds("wks") == ("wks",)
    assert check_kinds(" WKS, hks,wks ,shks") == ("wks", "hks", "shks")
    with pytest.raises(ValueError, match="unknown kind gps"):
        check_kinds("wks,gps")


def test_an_interrupted_write_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "manifest.csv"
    write_manifest(path, [ManifestRow("a.obj", status="ok")])
    before = path.read_bytes()

    class Boom(Exception):
        pass

    def fail(*args, **kwargs):
        raise Boom

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(Boom):
        write_manifest(path, [ManifestRow("b.obj")])
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["manifest.csv"]


def test_an_interrupted_batch_output_is_said_to_be_one(tmp_path):
    # a batch Ctrl-C'd in its first phase leaves a manifest and no grid: opened as a data set it
    # said only "no mesh files found" (stranger G14)
    from wksviewer.core.catalog import open_dataset

    write_manifest(tmp_path / "manifest.csv", [ManifestRow("a.obj", status="pending")])
    with pytest.raises(DatasetError) as caught:
        open_dataset(tmp_path)
    assert str(caught.value) == (
        f"{tmp_path}: a batch output without its grid.npz (the batch stopped before it made "
        f"the set's grid); run the same 'wksviewer batch ... -o {tmp_path}' again to finish it "
        "(it resumes)")
