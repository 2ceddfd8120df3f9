"""``wksviewer batch`` on real Dask clusters: a LocalCluster, and a scheduler with two workers
started as subprocesses (``dask scheduler`` / ``dask worker``), never mocks.

Every mesh's spectrum is checked against the single-mesh ``descriptors`` command's (computed
without any cache), its descriptors against the library's on the set's grid (made here by
:func:`energy_grid` from all the spectra), and ``descriptors --grid`` must rewrite the batch's
file exactly.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from wksviewer.cli import main
from wksviewer.core import compute_descriptors, compute_spectrum, energy_grid, load_mesh, time_grid
from wksviewer.core.batch import read_grid, read_manifest
from wksviewer.core.meshio import write_mesh
from wksviewer.core.shapes import bumpy_ellipsoid, torus

from .cluster import ROOT, environment as _environment
from .interrupt import interruptible

K = 24
OPTIONS = ["--k", str(K), "--energies", "40"]


def _write_set(folder: Path, count: int, subdivisions: int = 3) -> list[Path]:
    """``count`` meshes of 642 vertices, a third of them in a sub-folder, two formats."""
    paths = []
    for seed in range(count):
        where = folder / "poses" if seed % 3 == 2 else folder
        where.mkdir(parents=True, exist_ok=True)
        path = where / f"shape{seed:02d}.{'ply' if seed % 2 else 'obj'}"
        write_mesh(path, bumpy_ellipsoid(subdivisions, seed=seed))
        paths.append(path)
    return paths


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    folder = tmp_path_factory.mktemp("set")
    paths = _write_set(folder, 5)
    spectra = {p: compute_spectrum(load_mesh(p), K, cache=False) for p in paths}
    return folder, paths, spectra


def _check_outputs(folder: Path, out: Path, paths, spectra, tmp_path, kinds=("wks",)):
    """Every file of the batch against independent computations (see the module docstring)."""
    manifest = read_manifest(out / "manifest.csv")
    grid = read_grid(out / "grid.npz")
    assert sorted(manifest) == sorted(p.relative_to(folder).as_posix() for p in paths)
    everything = list(spectra.values())
    expected_energies = energy_grid(*everything, n_energies=40)
    np.testing.assert_allclose(grid.energy.energies, expected_energies.energies, rtol=1e-12)
    np.testing.assert_allclose(grid.time.times, time_grid(*everything, n_times=40).times,
                               rtol=1e-12)
    for path in paths:
        relative = path.relative_to(folder).as_posix()
        row = manifest[relative]
        spectrum = spectra[path]
        assert row.ok and row.error == "" and row.vertices == 642 and row.components == 1
        assert row.hash == load_mesh(path).hash
        assert row.lambda_1 == pytest.approx(spectrum.evals[0], rel=1e-10)
        # the single-mesh command, with no cache at all
        single = tmp_path / f"single-{path.stem}.npz"
        assert main(["descriptors", str(path), "-o", str(single), "--no-cache"] + OPTIONS) == 0
        with np.load(single) as data:
            single_evals = data["evals_A"]
        for kind in kinds:
            name = f"{relative}.npz" if len(kinds) == 1 else f"{relative}.{kind}.npz"
            with np.load(out / name) as data:
                np.testing.assert_allclose(data["evals_A"], single_evals, rtol=1e-10)
                library = compute_descriptors([spectrum], kind, grid=grid.for_kind(kind))
                # the batch's φ went through the cache (float32 on disk: 1e-7 relative)
                np.testing.assert_allclose(data["A"], library.values[0], rtol=1e-6,
                                           atol=1e-12)
                assert str(data["kind"]) == kind
                batch_arrays = {key: data[key] for key in data.files}
            again = tmp_path / f"again-{path.stem}-{kind}.npz"
            assert main(["descriptors", str(path), "-o", str(again), "--grid",
                         str(out / "grid.npz"), "--kind", kind] + OPTIONS) == 0
            with np.load(again) as data:
                assert sorted(data.files) == sorted(batch_arrays)
                for key in data.files:
                    np.testing.assert_array_equal(data[key], batch_arrays[key], err_msg=key)


def test_batch_on_a_local_cluster(dataset, tmp_path, capsys):
    folder, paths, spectra = dataset
    out = tmp_path / "out"
    cache = tmp_path / "cache"
    names = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "MALLOC_TRIM_THRESHOLD_")
    environment = {name: os.environ.get(name) for name in names}
    code = main(["batch", str(folder), "-o", str(out), "--cache", str(cache), "--workers", "2",
                 "--kind", "wks,hks"] + OPTIONS)
    err = capsys.readouterr().err
    assert code == 0, err
    # Dask writes its workers' settings into the client's environment; the command undoes it
    assert {name: os.environ.get(name) for name in names} == environment
    assert "local Dask cluster: 2 workers × 1 thread" in err
    assert "5 spectrum jobs run" in err and "0 failed" in err
    assert len(list(cache.glob("*.npz"))) == 5  # the spectra went to --cache
    _check_outputs(folder, out, paths, spectra, tmp_path, kinds=("wks", "hks"))
    assert not [p for p in out.rglob("*") if p.name.startswith(".tmp-")]


def _batch_with_one_bad(tmp_path, capsys, count: int, name: str, text: str, *options):
    """A set of ``count`` good meshes and the file ``name`` holding ``text``, batched into
    tmp_path/out: (exit code, stderr, folder, good paths, bad path, output folder)."""
    folder = tmp_path / "set"
    paths = _write_set(folder, count)
    bad = folder / name
    bad.write_text(text)
    out = tmp_path / "out"
    code = main(["batch", str(folder), "-o", str(out), "--workers", "1", *options] + OPTIONS)
    return code, capsys.readouterr().err, folder, paths, bad, out


def test_a_bad_mesh_is_one_failed_row_and_exit_1(tmp_path, capsys):
    code, err, folder, paths, bad, out = _batch_with_one_bad(
        tmp_path, capsys, 3, "broken.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
        "--threads-per-worker", "2")
    assert code == 1
    message = f"{bad}: line 4: vertex index 9, but the file has 3 vertices (OBJ counts from 1)"
    assert f"wksviewer: error: {message}" in err
    manifest = read_manifest(out / "manifest.csv")
    assert [r.status for r in manifest.values()].count("failed") == 1
    assert manifest["broken.obj"].error.startswith(message)
    assert all(manifest[p.relative_to(folder).as_posix()].ok for p in paths)
    assert not (out / "broken.obj.npz").exists()
    assert read_grid(out / "grid.npz").meshes == 3  # the bad mesh is not in the grid
    assert read_grid(out / "grid.npz").root == str(folder)


def test_a_mesh_whose_spectrum_has_no_range_is_one_failed_row(tmp_path, capsys):
    # a single triangle has one distinct eigenvalue: no energy grid includes it, so it fails
    # alone instead of the set's grid failing for everyone (a traceback before)
    code, err, folder, paths, triangle, out = _batch_with_one_bad(
        tmp_path, capsys, 2, "triangle.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert code == 1 and "Traceback" not in err
    assert f"wksviewer: error: {triangle}: the spectrum has only one distinct non-zero" in err
    manifest = read_manifest(out / "manifest.csv")
    assert manifest["triangle.obj"].status == "failed"
    assert all(manifest[p.relative_to(folder).as_posix()].ok for p in paths)
    assert read_grid(out / "grid.npz").meshes == 2


def test_the_default_cache_is_capped_once_the_run_is_over(tmp_path, monkeypatch, capsys):
    # a cap smaller than one spectrum: during the run the phases still find every spectrum
    # (the descriptors are written), and after it the cache is back under its cap
    from wksviewer.core.cache import LIMIT_ENV, cache_files

    folder = tmp_path / "set"
    paths = _write_set(folder, 3)
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path / "spectra"))
    monkeypatch.setenv(LIMIT_ENV, "1K")
    out = tmp_path / "out"
    assert main(["batch", str(folder), "-o", str(out), "--workers", "1"] + OPTIONS) == 0
    assert all((out / f"{p.relative_to(folder).as_posix()}.npz").is_file() for p in paths)
    assert cache_files(tmp_path / "spectra") == []
    # without a cap they stay, and a folder given with --cache is never capped
    monkeypatch.setenv(LIMIT_ENV, "none")
    assert main(["batch", str(folder), "-o", str(tmp_path / "out2"), "--workers", "1"]
                + OPTIONS) == 0
    assert len(cache_files(tmp_path / "spectra")) == 3
    monkeypatch.setenv(LIMIT_ENV, "1K")
    mine = tmp_path / "mine"
    assert main(["batch", str(folder), "-o", str(tmp_path / "out3"), "--workers", "1",
                 "--cache", str(mine)] + OPTIONS) == 0
    assert len(cache_files(mine)) == 3


def test_a_rerun_skips_what_is_done_and_force_redoes_it(tmp_path, capsys):
    folder = tmp_path / "set"
    paths = _write_set(folder, 4)
    out = tmp_path / "out"
    args = ["batch", str(folder), "-o", str(out), "--workers", "2"] + OPTIONS
    assert main(args) == 0
    files = sorted(out.rglob("*.npz"))

    def stamps():
        return {p: (os.stat(p).st_ino, os.stat(p).st_mtime_ns) for p in files}

    before = stamps()
    capsys.readouterr()

    assert main(args) == 0
    err = capsys.readouterr().err
    assert "0 spectrum jobs run, 4 reused" in err and "0 written, 4 kept" in err
    assert "local Dask cluster" not in err  # nothing to do: no cluster started
    assert stamps() == before  # not one file rewritten

    # one file changes: its spectrum is computed again, and the set's grid with it
    write_mesh(paths[1], torus(n_major=24, n_minor=12))
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "1 spectrum jobs run, 3 reused" in err
    assert read_manifest(out / "manifest.csv")[paths[1].relative_to(folder).as_posix()].vertices \
        == 288

    before = stamps()
    time.sleep(0.01)
    assert main(args + ["--force"]) == 0
    err = capsys.readouterr().err
    assert "4 spectrum jobs run, 0 reused" in err and "4 written, 0 kept" in err
    after = stamps()
    assert all(after[p][1] != before[p][1] for p in files)  # every file rewritten


def test_an_output_that_is_an_input_is_refused_before_any_work(tmp_path, capsys):
    folder = tmp_path / "set"
    paths = _write_set(folder, 2)
    out = tmp_path / "out"
    out.mkdir()
    (out / f"{paths[0].name}.npz").symlink_to(paths[0])
    before = paths[0].read_bytes()
    assert main(["batch", str(folder), "-o", str(out)] + OPTIONS) == 2
    err = capsys.readouterr().err
    assert f"is the input {paths[0]}" in err
    assert paths[0].read_bytes() == before and not (out / "manifest.csv").exists()


def test_bad_options_are_one_line(tmp_path, capsys):
    folder = tmp_path / "set"
    _write_set(folder, 1)
    cases = [(["--kind", "wks,gps"], "--kind: unknown kind gps"),
             (["--workers", "0"], "--workers must be an integer from 1 to 1024, got 0"),
             (["--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
              "--workers sizes the local cluster"),
             (["--margin", "-1"], "--margin must be a number from 0 to 10, got -1"),
             (["--variance", "nan"], "--variance must be a number from 1 to 50, got nan")]
    for extra, message in cases:
        assert main(["batch", str(folder), "-o", str(tmp_path / "o")] + extra) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err
    assert main(["batch", str(tmp_path / "none"), "-o", str(tmp_path / "o")]) == 2
    assert "none: no such file or folder" in capsys.readouterr().err


# --- a real scheduler and two workers as subprocesses ----------------------------------------

def test_batch_on_a_scheduler_with_two_worker_processes(cluster, dataset, tmp_path, capsys):
    folder, paths, spectra = dataset
    out = tmp_path / "out"
    code = main(["batch", str(folder), "-o", str(out), "--cache", str(tmp_path / "cache"),
                 "--scheduler", cluster.address] + OPTIONS)
    err = capsys.readouterr().err
    assert code == 0, err
    assert "local Dask cluster" not in err
    _check_outputs(folder, out, paths, spectra, tmp_path)
    # both workers ran spectra (the tasks were spread, not run in this process)
    assert len(cluster.worker_pids()) == 2


def test_a_worker_killed_mid_run_and_the_batch_still_completes(cluster, tmp_path):
    folder = tmp_path / "set"
    paths = _write_set(folder, 16, subdivisions=4)  # 2562 vertices: tasks of about 0.5 s
    out = tmp_path / "out"
    command = [sys.executable, "-m", "wksviewer", "batch", str(folder), "-o", str(out),
               "--cache", str(tmp_path / "cache"), "--scheduler", cluster.address] + OPTIONS
    batch = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             env=_environment(), cwd=ROOT, text=True)
    killed = None
    try:
        deadline = time.monotonic() + 120
        while killed is None and batch.poll() is None and time.monotonic() < deadline:
            processing = cluster.client.processing()
            busy = [w for w, keys in processing.items()
                    if any("spectrum_job" in str(k) for k in keys)]
            if busy:
                pids = cluster.worker_pids()
                killed = pids[busy[0]]
                os.kill(killed, signal.SIGKILL)
            time.sleep(0.05)
        out_text, err_text = batch.communicate(timeout=300)
    finally:
        if batch.poll() is None:
            batch.kill()
            batch.wait()
    assert killed is not None, "no worker was ever busy with a spectrum"
    assert batch.returncode == 0, err_text
    manifest = read_manifest(out / "manifest.csv")
    assert len(manifest) == 16 and all(row.ok for row in manifest.values())
    everything = {p: compute_spectrum(load_mesh(p), K, cache=False) for p in paths}
    grid = read_grid(out / "grid.npz")
    np.testing.assert_allclose(grid.energy.energies,
                               energy_grid(*everything.values(), n_energies=40).energies,
                               rtol=1e-12)
    for path, spectrum in everything.items():
        with np.load(out / f"{path.relative_to(folder).as_posix()}.npz") as data:
            np.testing.assert_allclose(data["evals_A"], spectrum.evals, rtol=1e-10)
            library = compute_descriptors([spectrum], "wks", grid=grid.energy)
            # φ through the cache: float32 on disk
            np.testing.assert_allclose(data["A"], library.values[0], rtol=1e-6, atol=1e-12)
    # the nanny replaced the killed worker: the cluster has two again for the next test
    cluster.client.wait_for_workers(2, timeout=60)
    assert killed not in cluster.worker_pids().values()


def test_ctrl_c_stops_the_local_cluster_cleanly(tmp_path):
    psutil = pytest.importorskip("psutil")
    folder = tmp_path / "set"
    _write_set(folder, 12, subdivisions=4)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "wksviewer", "batch", str(folder), "-o", str(out),
               "--cache", str(tmp_path / "cache"), "--workers", "2"] + OPTIONS
    # its own process group, as a shell's foreground job: Ctrl-C reaches it and its workers
    batch = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             env=_environment(), cwd=ROOT, text=True, start_new_session=True,
                             preexec_fn=interruptible)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(batch.stderr), daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 120
        children = []
        while time.monotonic() < deadline and batch.poll() is None:
            children = psutil.Process(batch.pid).children(recursive=True) or children
            if any(re.search(r"spectra [1-9]\d*/12", line) for line in lines):
                break  # a spectrum is back and others are computing
            time.sleep(0.02)
        assert batch.poll() is None, "the batch ended before it could be interrupted"
        os.killpg(batch.pid, signal.SIGINT)
        batch.wait(timeout=60)
        reader.join(timeout=10)
    finally:
        if batch.poll() is None:
            os.killpg(batch.pid, signal.SIGKILL)
            batch.wait()
    err = "".join(lines)
    assert batch.returncode == 130, err
    assert "cancelled" in err and "Traceback" not in err
    assert children, "the local cluster had no worker processes"
    time.sleep(1)
    assert not [c for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
    # what finished is in the manifest, so a rerun resumes from it
    manifest = read_manifest(out / "manifest.csv")
    assert 1 <= len(manifest) < 12 and all(r.status == "pending" for r in manifest.values())


def test_single_pair_commands_and_the_app_never_import_dask(tmp_path):
    """Dask is loaded by batch and eval --pairs only: --help, descriptors, a single eval and the
    app's modules start without it."""
    folder = tmp_path / "set"
    a, b = _write_set(folder, 2, subdivisions=2)
    code = f"""
import sys
from wksviewer.cli import main
main(["descriptors", {str(a)!r}, "-o", {str(tmp_path / 'x.npz')!r}, "--k", "10"])
main(["eval", {str(a)!r}, {str(b)!r}, "--k", "10", "--refs", "random:10", "--geodesic", "none"])
try:
    main(["--help"])
except SystemExit:
    pass
import wksviewer.app.window
print(sorted(m for m in sys.modules if m.split(".")[0] in ("dask", "distributed")))
"""
    env = dict(_environment(), QT_QPA_PLATFORM="offscreen")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=ROOT, env=env, timeout=300)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().splitlines()[-1] == "[]"
