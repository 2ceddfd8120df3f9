"""``wksviewer eval --pairs``: every pair as tasks on Dask, the summary over pairs, the per-pair
CSV and the mean curves, checked against evaluate_pair run here on the same spectra."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from wksviewer.cli import main
from wksviewer.core import compute_spectrum, load_mesh
from wksviewer.core.correspondence import Correspondence, write_ground_truth
from wksviewer.core.evaluation import evaluate_pair
from wksviewer.core.evaluation.pairs import mean_hit_curve, pairs_summary, read_pairs
from wksviewer.core.mesh import mesh_from_arrays
from wksviewer.core.meshio import write_mesh
from wksviewer.core.shapes import bumpy_ellipsoid

K = 30
OPTIONS = ["--k", str(K), "--refs", "fps:20", "--geodesic", "graph"]


@pytest.fixture
def pairs_file(tmp_path):
    """Three pairs of 642-vertex shapes, one of them with a permuted B and its ground truth."""
    folder = tmp_path / "data"
    (folder / "poses").mkdir(parents=True)
    for seed in range(3):
        write_mesh(folder / "poses" / f"p{seed}.obj", bumpy_ellipsoid(3, seed=seed))
    rest = bumpy_ellipsoid(3, seed=3)
    order = np.random.default_rng(0).permutation(rest.n_vertices)  # B's vertex j is A's order[j]
    inverse = np.argsort(order)
    write_mesh(folder / "shuffled.ply",
               mesh_from_arrays(rest.vertices[order], inverse[rest.faces]))
    write_ground_truth(folder / "shuffled.gt.txt", order)
    path = folder / "pairs.csv"
    path.write_text("A,B,gt\n# three pairs\nposes/p0.obj,poses/p1.obj\n"
                    "poses/p0.obj, poses/p2.obj,identity\n\n"
                    "poses/p1.obj,shuffled.ply,shuffled.gt.txt\n")
    return path


def _expected(pairs, cache, fps_space="union"):
    evaluations = []
    for pair in pairs:
        a, b = load_mesh(pair.a), load_mesh(pair.b)
        truth = Correspondence.identity(a.n_vertices, b.n_vertices) if pair.truth == "identity" \
            else Correspondence.read(pair.truth, a.n_vertices, b.n_vertices)
        spectra = [compute_spectrum(m, K, cache=cache) for m in (a, b)]
        evaluations.append(evaluate_pair(a, b, *spectra, truth, references="fps:20",
                                         geodesic="graph", fps_space=fps_space))
    return evaluations


def test_eval_pairs_on_a_local_cluster_matches_evaluate_pair(pairs_file, tmp_path, capsys):
    cache = tmp_path / "cache"
    table, plot = tmp_path / "pairs-out.csv", tmp_path / "mean.png"
    code = main(["eval", "--pairs", str(pairs_file), "--cache", str(cache), "--workers", "2",
                 "--csv", str(table), "--plot", str(plot)] + OPTIONS)
    out, err = capsys.readouterr()
    assert code == 0, err
    assert len(list(cache.glob("*.npz"))) == 4  # each of the 4 distinct meshes once

    pairs = read_pairs(pairs_file)
    assert [p.label for p in pairs] == ["poses/p0.obj → poses/p1.obj",
                                        "poses/p0.obj → poses/p2.obj",
                                        "poses/p1.obj → shuffled.ply"]
    expected = _expected(pairs, cache)
    # the per-pair CSV: one row per pair, descriptor and kind of reference points
    with open(table, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 3 * 3 * 2
    for row in rows:
        pair = next(p for p in pairs if p.label == f"{row['A']} → {row['B']}")
        result = expected[pairs.index(pair)][row["descriptor"]]
        if row["refs"] == "own":
            result = result.on_own_feature_points()
        assert int(row["points"]) == result.references.shape[0]
        for percent in (0.5, 1, 2):
            assert float(row[f"hit@{percent:g}"]) == pytest.approx(result.hit_rate(percent),
                                                                   abs=1e-6)
        assert float(row["princeton"]) == pytest.approx(result.princeton(), abs=1e-6)
    # the permuted pair is found as well as an unpermuted one would be: the ground truth is used
    shuffled = expected[2]["wks"]
    assert shuffled.hit_rate(2.0) > 0.2

    # the summary: the mean over pairs and its standard error, per descriptor
    summary = {(r.kind, r.points): r for r in pairs_summary(expected)}
    wks_own = summary[("wks", "own")]
    at_1 = np.array([e["wks"].on_own_feature_points().hit_rate(1.0) for e in expected])
    assert wks_own.mean[1] == pytest.approx(at_1.mean())
    assert wks_own.standard_error[1] == pytest.approx(at_1.std(ddof=1) / np.sqrt(3))
    line = next(l for l in out.splitlines() if l.startswith("WKS") and " own " in l)
    assert f"{100 * at_1.mean():.1f} ± {100 * at_1.std(ddof=1) / np.sqrt(3):.1f}" in line
    assert out.splitlines()[0].startswith("3 pairs, references fps:20")
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the mean curve is the mean of each pair's hit rate at each percentage
    percents = np.array([0.5, 1.0, 3.0])
    np.testing.assert_allclose(mean_hit_curve([e["hks"] for e in expected], percents),
                               [np.mean([e["hks"].hit_rate(p) for e in expected])
                                for p in percents])


def test_eval_pairs_on_a_scheduler_with_two_worker_processes(cluster, pairs_file, tmp_path,
                                                             capsys):
    cache = tmp_path / "cache"
    code = main(["eval", "--pairs", str(pairs_file), "--cache", str(cache), "--scheduler",
                 cluster.address, "--descriptors", "wks", "--fps-space", "own"] + OPTIONS)
    out, err = capsys.readouterr()
    assert code == 0, err
    expected = _expected(read_pairs(pairs_file), cache, fps_space="own")
    at_1 = np.array([e["wks"].hit_rate(1.0) for e in expected])
    line = next(l for l in out.splitlines() if l.startswith("WKS"))
    assert f"{100 * at_1.mean():.1f} ± {100 * at_1.std(ddof=1) / np.sqrt(3):.1f}" in line


def test_a_failed_pair_is_one_line_and_exit_1(pairs_file, tmp_path, capsys):
    with open(pairs_file, "a") as handle:
        handle.write("poses/p0.obj,poses/missing.obj\nposes/p0.obj,shuffled.ply\n")
    code = main(["eval", "--pairs", str(pairs_file), "--workers", "1",
                 "--descriptors", "wks"] + OPTIONS)
    out, err = capsys.readouterr()
    assert code == 1
    missing = pairs_file.parent / "poses" / "missing.obj"
    assert f"wksviewer: error: poses/p0.obj → poses/missing.obj: {missing}: no such file" in err
    # the last pair (identity onto the permuted copy) is poor but valid: it is in the table
    assert out.splitlines()[0].startswith("4 pairs")
    assert "(1 of 5 pairs failed and are not in the table)" in out


def test_pairs_options_are_one_line(pairs_file, tmp_path, capsys):
    cases = [(["--pairs", str(pairs_file), "a.obj"], "give either two meshes A B or --pairs"),
             (["--pairs", str(pairs_file), "--gt", "x.txt"], "--gt: with --pairs"),
             (["--pairs", str(pairs_file), "--no-cache", "--scheduler", "tcp://127.0.0.1:1"],
              "--no-cache: the workers of --scheduler"),
             (["--pairs", str(tmp_path / "none.csv")], "none.csv: cannot be read"),
             (["--pairs", str(pairs_file), "--csv", str(pairs_file)], "is the input"),
             (["a.obj"], "give two meshes A B, or --pairs PAIRS.csv")]
    for extra, message in cases:
        assert main(["eval"] + extra) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err
    bad = tmp_path / "bad.csv"
    bad.write_text("A,B\nonly-one.obj\n")
    assert main(["eval", "--pairs", str(bad)]) == 2
    assert "bad.csv: line 2: expected A,B or A,B,ground-truth" in capsys.readouterr().err


def test_the_default_cache_is_capped_once_the_pairs_are_evaluated(pairs_file, tmp_path,
                                                                   monkeypatch, capsys):
    from wksviewer.core.cache import LIMIT_ENV, cache_files

    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path / "spectra"))
    monkeypatch.setenv(LIMIT_ENV, "1K")  # less than one spectrum
    table = tmp_path / "pairs-out.csv"
    code = main(["eval", "--pairs", str(pairs_file), "--workers", "1", "--csv", str(table)]
                + OPTIONS)
    assert code == 0, capsys.readouterr().err
    assert len(read_pairs(pairs_file)) == 3 and table.is_file()  # every pair found its spectra
    assert cache_files(tmp_path / "spectra") == []
