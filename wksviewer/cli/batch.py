"""``wksviewer batch``: spectra and descriptors of a whole data set, as tasks on Dask.

::

    wksviewer batch INPUT... -o OUTDIR [--kind wks[,hks,shks]] [--k 300] [--energies 100]
                    [--variance 7] [--margin σ|whole-range|paper-text] [--cache DIR] [--force]
                    [--workers N] [--threads-per-worker T] [--scheduler ADDRESS]

Phase 1 computes every mesh's spectrum (one task each, into the content-hash keyed spectrum
cache), phase 2 the set's one energy and time grid from all of them, phase 3 every mesh's
descriptors on it (one task each). The files are described in :mod:`wksviewer.core.batch`.
A rerun keeps what is done and valid (same file, same settings, same grid, outputs readable)
unless ``--force``; a bad mesh is one failed row and a line on stderr, and the exit status is 1.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

from ._cluster import DaskCluster, add_cluster_arguments, check_cluster_arguments, run_jobs
from ._common import (CommandError, TextProgress, add_margin_argument, add_spectrum_arguments,
                      check_spectrum_options, margin_of)

__all__ = ["register", "run"]


def register(sub) -> None:
    """Add the ``batch`` sub-command to ``sub`` (argparse sub-parsers)."""
    p = sub.add_parser(
        "batch", help="spectra and descriptors of a whole data set, on a Dask cluster",
        description="Compute every mesh's spectrum (cached by content hash), one energy and "
        "time grid for the whole set, and every mesh's descriptors on it, as tasks on Dask. "
        "Writes OUTDIR/REL.npz per mesh (the arrays `descriptors` writes for one mesh; "
        "REL.KIND.npz with several kinds), OUTDIR/manifest.csv and OUTDIR/grid.npz.")
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="mesh files, folders (searched recursively) or glob patterns")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    p.add_argument("--kind", default="wks", metavar="LIST",
                   help="wks (default), hks, shks, or a comma-separated list of them")
    add_margin_argument(p)
    p.add_argument("--cache", metavar="DIR",
                   help="spectrum cache folder, which every worker must see (default the "
                   "normal spectrum cache)")
    p.add_argument("--force", action="store_true",
                   help="recompute every output, even those a previous run left valid "
                   "(spectra still come from the cache)")
    add_spectrum_arguments(p)
    add_cluster_arguments(p)
    p.set_defaults(run=run)


def _settings(args):
    from ..core.batch import BatchSettings, check_kinds

    try:
        kinds = check_kinds(args.kind)
    except ValueError as exc:
        raise CommandError(f"--kind: {exc}") from None
    check_spectrum_options(args)
    margin = margin_of(args)
    check_cluster_arguments(args)
    return BatchSettings(args.k, kinds, args.energies, float(args.variance), float(margin),
                         args.laplacian, args.solver)


def _refuse_inputs_as_outputs(entries, outputs) -> None:
    """No output may be one of the inputs (by path, symlink or hard link): the test of
    :func:`~wksviewer.core.files.same_file`, by a set of (device, inode) so that a set of
    thousands of meshes is not thousands squared comparisons."""
    import os

    inputs = {}
    for entry in entries:
        stat = os.stat(entry.path)
        inputs[(stat.st_dev, stat.st_ino)] = entry.path
    for path in outputs:
        try:
            stat = os.stat(path)
        except OSError:
            continue
        if (stat.st_dev, stat.st_ino) in inputs:
            raise CommandError(f"{path}: is the input {inputs[(stat.st_dev, stat.st_ino)]}; "
                               "choose another output folder")


def run(args) -> int:
    from ..core.cache import cache_dir, prune_after_run
    from ..core.batch import (GRID_NAME, MANIFEST_NAME, descriptor_job, output_paths,
                              outputs_valid, read_grid, read_manifest, set_grids, spectrum_job,
                              write_grid, write_manifest)
    from ..core.dataset import DatasetError, file_digest, find_meshes

    settings = _settings(args)
    try:
        entries = find_meshes(args.inputs)
    except DatasetError as exc:
        raise CommandError(str(exc)) from None
    outdir = Path(args.output).absolute()
    if outdir.exists() and not outdir.is_dir():
        raise CommandError(f"{args.output}: is a file, not a folder (-o)")
    if not outdir.parent.is_dir():
        raise CommandError(f"{args.output}: the folder {outdir.parent} does not exist (-o)")
    manifest_path, grid_path = outdir / MANIFEST_NAME, outdir / GRID_NAME
    outputs = {e.relative: output_paths(outdir, e.relative, settings.kinds) for e in entries}
    _refuse_inputs_as_outputs(entries, [manifest_path, grid_path] +
                              [p for paths in outputs.values() for p in paths.values()])
    outdir.mkdir(exist_ok=True)

    previous, previous_grid = {}, None
    if not args.force:
        try:
            previous = read_manifest(manifest_path)
            previous_grid = read_grid(grid_path) if grid_path.exists() else None
        except DatasetError as exc:
            print(f"wksviewer: warning: {exc}; recomputing everything", file=sys.stderr)
            previous, previous_grid = {}, None

    scratch = None
    if args.no_cache:  # the phases still pass spectra through a cache: a private one, removed
        scratch = Path(tempfile.mkdtemp(dir=outdir, prefix=".spectra-"))
        cache = scratch
    else:
        cache = Path(args.cache).absolute() if args.cache else cache_dir().absolute()

    # rows reused from the previous run: same file, same spectrum settings, finished
    rows, todo = {}, []
    for entry in entries:
        old = previous.get(entry.relative)
        if (old is not None and old.ok and previous_grid is not None
                and settings.same_spectra(previous_grid.settings)
                and old.file_sha256 == file_digest(entry.path)):
            rows[entry.relative] = old
        else:
            todo.append(entry)
    reused = set(rows)
    failed = []

    def report_failure(row):
        failed.append(row.file)
        print(f"\nwksviewer: error: {row.error}", file=sys.stderr)

    def write_rows():
        write_manifest(manifest_path, [rows[e.relative] for e in entries if e.relative in rows])

    bar = TextProgress("batch")
    written = kept = 0
    try:
        with DaskCluster(args) as cluster:
            calls = [(str(e.path), e.relative, settings, str(cache)) for e in todo]
            for number, row in run_jobs(cluster, spectrum_job, calls, bar, "spectra", 0.0, 0.9):
                entry = todo[number]
                if isinstance(row, BaseException):
                    row = _failed_row(entry.relative, row)
                rows[entry.relative] = row
                if row.status == "failed":
                    report_failure(row)
            write_rows()
            good = [rows[e.relative] for e in entries if rows[e.relative].status != "failed"]
            if not good:
                bar.done("no mesh succeeded")
                print(f"wksviewer: all {len(entries)} meshes failed; wrote {manifest_path}",
                      file=sys.stderr)
                return 1
            try:
                grid = set_grids([r.bounds for r in good], settings, entries[0].root)
            except ValueError as exc:  # each has a range, but not one they all share
                bar.done("no shared grid")
                print(f"wksviewer: error: {entries[0].root}: {exc}: no descriptors written; "
                      f"wrote {manifest_path}", file=sys.stderr)
                return 1
            same_grid = grid.same_as(previous_grid)
            if not same_grid:
                write_grid(grid_path, grid)
            paths = {e.relative: str(e.path) for e in entries}
            jobs = []
            for row in good:
                if (same_grid and row.file in reused
                        and outputs_valid(outputs[row.file], grid, row.vertices)):
                    kept += 1
                else:
                    jobs.append(row)
            calls = [(paths[r.file], r, grid, outputs[r.file], str(cache)) for r in jobs]
            for number, row in run_jobs(cluster, descriptor_job, calls, bar, "descriptors",
                                        0.9, 1.0):
                if isinstance(row, BaseException):
                    row = _failed_row(jobs[number].file, row, jobs[number])
                rows[row.file] = row
                if row.ok:
                    written += 1
                else:
                    report_failure(row)
    finally:
        # on Ctrl-C too: what is finished is recorded, so a rerun resumes from it
        if rows:
            write_rows()
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)
        elif not args.cache:  # the user's cache: capped once the phases are done with it
            prune_after_run(cache)
    bar.done(f"{len(entries)} meshes")
    computed = len(entries) - len(reused)
    print(f"wksviewer: {len(entries)} meshes: {computed} spectrum jobs run, {len(reused)} "
          f"reused from the last run; descriptors of {written} written, {kept} kept; "
          f"{len(failed)} failed. Wrote {manifest_path}", file=sys.stderr)
    return 1 if failed else 0


def _failed_row(relative, exc, row=None):
    from dataclasses import replace

    from ..core.batch import ManifestRow

    error = f"{relative}: " + " ".join(f"{type(exc).__name__}: {exc}".split())
    base = row if row is not None else ManifestRow(relative)
    return replace(base, status="failed", error=error)
