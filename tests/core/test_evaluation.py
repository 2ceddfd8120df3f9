"""Evaluation (hit rates of Fig. 8, Princeton errors) on cases whose answer is known."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from wksviewer.cli import main
from wksviewer.core import compute_spectrum, mesh_from_arrays
from wksviewer.core.distance import best_matches, feature_distance, rank_of
from wksviewer.core.correspondence import Correspondence, CorrespondenceError
from wksviewer.core.evaluation import (DescriptorEvaluation, choose_references, compare_paired, evaluate_pair,
                                     hit_rate_at, hit_rate_curve, match_ranks, parse_references,
                                     princeton_curve, standard_error)

from wksviewer.core.shapes import bumpy_ellipsoid


def permuted(mesh, seed=3):
    """Mesh B with vertex j = vertex perm[j] of ``mesh``, and perm (B's ground truth)."""
    perm = np.random.default_rng(seed).permutation(mesh.n_vertices)
    inverse = np.argsort(perm)
    return mesh_from_arrays(mesh.vertices[perm], inverse[mesh.faces], name="permuted"), perm


def write_obj(path, mesh):
    with open(path, "w") as out:
        for v in mesh.vertices:
            out.write(f"v {v[0]:.17g} {v[1]:.17g} {v[2]:.17g}\n")
        for f in mesh.faces + 1:
            out.write(f"f {f[0]} {f[1]} {f[2]}\n")


@pytest.fixture(scope="module")
def bumpy():
    mesh = bumpy_ellipsoid(3)
    return mesh, compute_spectrum(mesh, 40)


# ------------------------------------------------------------------ ranks on arrays


@pytest.mark.parametrize("metric", ["wks", "l2"])
def test_identical_descriptors_rank_zero(metric):
    values = np.random.default_rng(0).uniform(0.1, 1.0, size=(300, 16))
    truth = Correspondence.identity(300, 300)
    refs = np.arange(0, 300, 7)
    ranks, best = match_ranks(values, values, refs, truth, metric, 0.5)
    assert (ranks == 0).all()
    assert (best == refs).all()
    k, percent, rates = hit_rate_curve(ranks, 300, 5.0)
    assert k[0] == 1 and percent[0] == pytest.approx(100 / 300)
    assert (rates == 1.0).all()


def test_permuted_descriptors_with_their_map():
    rng = np.random.default_rng(1)
    values_a = rng.uniform(0.1, 1.0, size=(250, 12))
    perm = rng.permutation(250)
    values_b = values_a[perm]  # B's vertex j is A's vertex perm[j]
    truth = Correspondence(perm, 250)
    refs = np.arange(250)
    ranks, best = match_ranks(values_a, values_b, refs, truth, "wks", 1.0)
    assert (ranks == 0).all()
    assert (perm[best] == refs).all()
    # the same descriptors judged against the identity (the wrong map) mostly miss
    wrong, _ = match_ranks(values_a, values_b, refs, Correspondence.identity(250, 250), "wks")
    assert (wrong > 0).mean() > 0.95


def test_ranks_built_to_be_known():
    # B's descriptors are 0, 1, ..., n-1 on a line; every reference of A sits at 0, so the
    # t-th vertex of B is exactly the t-th best match
    n = 200
    values_b = np.arange(n, dtype=float)[:, None]
    values_a = np.zeros((n, 1))
    truth = Correspondence(np.arange(n)[::-1].copy(), n)  # A's vertex a ↔ B's vertex n-1-a
    refs = np.array([199, 190, 150, 100, 0])
    ranks, best = match_ranks(values_a, values_b, refs, truth, "l2")
    assert list(ranks) == [0, 9, 49, 99, 199]
    assert (best == 0).all()
    # k = round(p·n/100): 1 % of 200 is the 2 best matches
    assert hit_rate_at(ranks, n, 1.0) == pytest.approx(1 / 5)
    assert hit_rate_at(ranks, n, 5.0) == pytest.approx(2 / 5)  # ranks 0 and 9 are < 10
    assert hit_rate_at(ranks, n, 25.0) == pytest.approx(3 / 5)  # k = 50
    assert hit_rate_at(ranks, n, 50.0) == pytest.approx(4 / 5)  # k = 100 > rank 99
    _, _, rates = hit_rate_curve(ranks, n, 100.0)
    assert rates[0] == pytest.approx(0.2) and rates[9] == pytest.approx(0.4)
    assert rates[8] == pytest.approx(0.2) and rates[-1] == pytest.approx(1.0)


def test_rank_agrees_with_best_matches_order_under_ties():
    rng = np.random.default_rng(5)
    values_b = rng.integers(0, 4, size=(120, 2)).astype(float)  # many exact ties
    values_a = rng.integers(0, 4, size=(30, 2)).astype(float)
    truth = Correspondence(rng.integers(0, 30, size=120), 30)
    refs = np.flatnonzero(truth.has_target)
    ranks, best = match_ranks(values_a, values_b, refs, truth, "l2")
    for a, rank, b in zip(refs, ranks, best):
        order = list(best_matches(feature_distance("l2", values_a[a], values_b), 120))
        assert rank == min(order.index(t) for t in truth.targets(a))
        assert b == order[0]


def test_unusable_target_vertices_are_never_matched():
    values = np.ones((10, 3))
    values[4] = 2.0
    usable = np.ones(10, bool)
    usable[0] = False  # identical to the reference, but on no face
    truth = Correspondence.identity(10, 10)
    ranks, best = match_ranks(values, values, np.array([1]), truth, "l2", usable_b=usable)
    assert best[0] == 1 and ranks[0] == 0


def test_princeton_curve_counts_errors_at_or_below_threshold():
    errors = np.array([0.0, 0.01, 0.05, 0.3])
    curve = princeton_curve(errors, np.array([0.0, 0.02, 0.05, 0.25]))
    assert list(curve) == [0.25, 0.5, 0.75, 0.75]


# ------------------------------------------------------------------ ground truth and refs


def test_ground_truth_file(tmp_path):
    path = tmp_path / "gt.txt"
    path.write_text("# B → A\n2\n-1\n0\n\n0\n")
    truth = Correspondence.read(path, 3, 4)
    assert list(truth.source_of_target) == [2, -1, 0, 0]
    assert list(truth.targets(0)) == [2, 3] and list(truth.targets(1)) == []
    assert list(truth.has_target) == [True, False, True]


@pytest.mark.parametrize("text, message", [
    ("0\n1\n", "holds 2 indices, but the mesh has 3 vertices (one line per vertex of B"),
    ("0\n1\n7\n", "line 3: vertex 7, but the source mesh has only 3"),
    ("0\nabc\n1\n", "line 2: 'abc' is not a vertex index"),
    ("0\n-2\n1\n", "line 2: -2 is not a vertex index"),
])
def test_bad_ground_truth_file_names_file_and_problem(tmp_path, text, message):
    path = tmp_path / "gt.txt"
    path.write_text(text)
    with pytest.raises(CorrespondenceError) as info:
        Correspondence.read(path, 3, 3)
    assert str(path) in str(info.value) and message in str(info.value)


def test_evaluation_reads_ground_truth_with_the_perturb_reader(tmp_path):
    """One reader, one error class: evaluate's are perturb's (the format ``OUT.gt.txt`` has)."""
    from wksviewer.core import correspondence
    from wksviewer.core.mesh import MeshError

    assert issubclass(CorrespondenceError, ValueError) and not issubclass(CorrespondenceError,
                                                                          MeshError)
    truth = np.array([3, -1, 0, 2, 2], dtype=np.int64)
    path = tmp_path / "b.gt.txt"
    correspondence.write_ground_truth(path, truth)
    assert np.array_equal(Correspondence.read(path, 4, 5).source_of_target,
                          correspondence.read_ground_truth(path, 5, 4))


def test_identity_needs_equal_counts():
    with pytest.raises(CorrespondenceError, match="equal vertex counts"):
        Correspondence.identity(5, 6)


def test_reference_choices():
    assert str(parse_references("fps:100")) == "fps:100"
    assert str(parse_references("ALL")) == "all"
    for bad in ("fps", "random:0", "grid:5", "fps:-3"):
        with pytest.raises(ValueError, match="fps:COUNT"):
            parse_references(bad)
    candidates = np.zeros(50, bool)
    candidates[10:40] = True
    for spec in ("random:20", "all"):
        refs = choose_references(parse_references(spec), None, candidates, seed=4)
        assert candidates[refs].all() and len(set(refs)) == len(refs)
    same = choose_references(parse_references("random:20"), None, candidates, seed=4)
    assert (same == choose_references(parse_references("random:20"), None, candidates, seed=4)).all()
    assert len(choose_references(parse_references("random:500"), None, candidates)) == 30


def scored(kind, ranks, n_target=1000, references=None):
    ranks = np.asarray(ranks, np.int64)
    refs = np.arange(ranks.size) if references is None else np.asarray(references)
    return DescriptorEvaluation(kind, refs, ranks, np.zeros_like(ranks),
                                np.full(ranks.size, np.nan), n_target)


def test_paired_comparison_counts_and_exact_p():
    # N = 1000, so k = 10 at 1 %: ranks 0 hit, ranks 50 miss
    a = np.where(np.arange(30) < 20, 0, 50)  # hits 0..19
    b = np.where((np.arange(30) < 12) | ((np.arange(30) >= 20) & (np.arange(30) < 23)), 0, 50)
    c = compare_paired(scored("wks", a), scored("hks", b), 1.0)
    assert (c.references, c.hits_first, c.hits_second) == (30, 20, 15)
    assert (c.only_first, c.only_second) == (8, 3)  # 12..19 and 20..22
    # exact two-sided binomial test of 3 of 11 discordant pairs at p = 1/2, written out
    assert c.p_value == pytest.approx(2 * (1 + 11 + 55 + 165) / 2 ** 11, rel=1e-12)
    assert c.difference == pytest.approx(5 / 30)
    assert c.standard_error == pytest.approx(np.sqrt(11 - 25 / 30) / 30)
    assert c.within_noise and c.verdict() == "above (within noise)"
    # 20 discordant pairs all one way: far outside noise; no discordant pair: p = 1
    strong = compare_paired(scored("wks", np.zeros(20)), scored("hks", np.full(20, 50)))
    assert strong.p_value == pytest.approx(2 / 2 ** 20) and strong.verdict() == "above"
    assert compare_paired(scored("wks", a), scored("hks", a)).p_value == 1.0
    assert compare_paired(scored("wks", a), scored("hks", a)).verdict() == "tied"
    with pytest.raises(ValueError, match="different reference points"):
        compare_paired(scored("wks", a), scored("hks", a, references=np.arange(30) + 1))


def test_standard_error_is_binomial():
    assert standard_error(0.8, 100) == pytest.approx(0.04)
    assert standard_error(1.0, 50) == 0.0
    assert scored("wks", np.r_[np.zeros(80), np.full(20, 50)]).standard_error(1.0) == \
        pytest.approx(0.04)


# ------------------------------------------------------------------ whole pairs


def test_mesh_against_itself_is_perfect(bumpy):
    mesh, spectrum = bumpy
    truth = Correspondence.identity(mesh.n_vertices, mesh.n_vertices)
    evaluation = evaluate_pair(mesh, mesh, spectrum, spectrum, truth, references="fps:40",
                               geodesic="graph")
    for result in evaluation.results:
        assert len(result.references) == 40
        assert (result.ranks == 0).all(), result.kind
        assert result.hit_rate(0.01) == 1.0  # k = 1: the best match is the truth
        assert result.princeton(0.0) == 1.0 and (result.errors == 0).all()


def test_permuted_mesh_with_its_map(bumpy):
    mesh, spectrum = bumpy
    other, perm = permuted(mesh)
    spectrum_b = compute_spectrum(other, 40)
    truth = Correspondence(perm, mesh.n_vertices)
    evaluation = evaluate_pair(mesh, other, spectrum, spectrum_b, truth, references="random:100",
                               geodesic="heat")
    for result in evaluation.results:
        assert (result.ranks == 0).all(), result.kind
        assert (perm[result.best] == result.references).all()
        assert np.allclose(result.errors, 0.0)


def test_union_scores_every_kind_on_every_kinds_feature_points(bumpy):
    # a stretched copy (not an isometry), so ranks are not all zero
    mesh, spectrum = bumpy
    stretched = mesh.with_vertices(mesh.vertices * [1.0, 1.3, 0.8])
    spectrum_b = compute_spectrum(stretched, 40)
    truth = Correspondence.identity(mesh.n_vertices, mesh.n_vertices)
    own = evaluate_pair(mesh, stretched, spectrum, spectrum_b, truth, references="fps:15",
                        geodesic=None)
    union = evaluate_pair(mesh, stretched, spectrum, spectrum_b, truth, references="fps:15",
                          geodesic=None, fps_space="union")
    everyone = set().union(*(set(r.references.tolist()) for r in own.results))
    assert len(everyone) > 15  # the descriptors chose different points
    assert own.comparisons() == []  # different points: no paired test
    for alone, shared in zip(own.results, union.results):
        assert set(shared.references.tolist()) == everyone
        assert shared.own.sum() == 15
        mine = shared.on_own_feature_points()
        # the paper's protocol comes out of the union run unchanged
        first, second = np.argsort(mine.references), np.argsort(alone.references)
        assert (mine.references[first] == alone.references[second]).all()
        assert (mine.ranks[first] == alone.ranks[second]).all()
    assert (union["hks"].ranks > 0).any()
    comparisons = union.comparisons()
    assert [(c.first, c.second) for c in comparisons] == [("wks", "hks"), ("wks", "shks")]
    assert comparisons[0] == compare_paired(union["wks"], union["hks"])
    text = union.summary()
    assert "own 15" in text and f"all {len(everyone)}" in text and "McNemar p" in text
    with pytest.raises(ValueError, match="feature-point space"):
        evaluate_pair(mesh, mesh, spectrum, spectrum, truth, fps_space="mine")


def test_geodesic_errors_measure_the_miss(bumpy):
    # descriptors of A compared with B whose vertex order is permuted, but judged with a
    # ground truth that is off by a known vertex: the error is that vertex's distance
    mesh, spectrum = bumpy
    truth_map = np.arange(mesh.n_vertices)
    truth_map[[0, 5]] = truth_map[[5, 0]]  # claim 0 ↔ 5 and 5 ↔ 0
    truth = Correspondence(truth_map, mesh.n_vertices)
    evaluation = evaluate_pair(mesh, mesh, spectrum, spectrum, truth, kinds=["wks"],
                               references="all", geodesic="graph")
    result = evaluation["wks"]
    from wksviewer.core.geodesic import geodesic_distances

    expected = geodesic_distances(mesh, [5], "graph")[0, 0] / np.sqrt(mesh.area())
    row = {int(a): i for i, a in enumerate(result.references)}
    assert result.errors[row[0]] == pytest.approx(expected)
    assert result.errors[row[5]] == pytest.approx(expected)
    others = np.delete(result.errors, [row[0], row[5]])
    assert (others == 0).all()


def test_cancel_stops_evaluation(bumpy):
    from wksviewer.core import Cancelled

    mesh, spectrum = bumpy
    truth = Correspondence.identity(mesh.n_vertices, mesh.n_vertices)
    with pytest.raises(Cancelled):
        evaluate_pair(mesh, mesh, spectrum, spectrum, truth, references="all",
                      cancel=lambda: True)


# ------------------------------------------------------------------ command line


def test_eval_command_writes_csv_and_png(tmp_path, capsys):
    mesh = bumpy_ellipsoid(3)
    other, perm = permuted(mesh)
    a, b = tmp_path / "a.obj", tmp_path / "b.obj"
    write_obj(a, mesh)
    write_obj(b, other)
    gt = tmp_path / "gt.txt"
    gt.write_text("\n".join(str(int(p)) for p in perm) + "\n")
    out_csv, out_png = tmp_path / "curve.csv", tmp_path / "curve.png"
    status = main(["eval", str(a), str(b), "--gt", str(gt), "--descriptors", "wks,hks",
                   "--refs", "random:50", "--k", "40", "--plot", str(out_png), "--csv",
                   str(out_csv)])
    assert status == 0
    printed = capsys.readouterr()
    assert "hit@1%" in printed.out and "WKS" in printed.out and "HKS" in printed.out
    assert "eval [" in printed.err  # the progress bar
    with open(out_csv) as table:
        rows = list(csv.DictReader(table))
    assert list(rows[0]) == ["measure", "descriptor", "k", "x", "value"]
    hits = [r for r in rows if r["measure"] == "hit_rate" and r["descriptor"] == "wks"]
    assert len(hits) == round(0.05 * mesh.n_vertices)  # k = 1..5 % of N
    assert float(hits[0]["x"]) == pytest.approx(100 / mesh.n_vertices, rel=1e-5)
    assert all(float(r["value"]) == 1.0 for r in hits)  # a permuted copy: always rank 0
    assert {r["descriptor"] for r in rows if r["measure"] == "princeton"} == {"wks", "hks"}
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_eval_command_default_fps_reports_own_and_union_points(tmp_path, capsys):
    mesh = bumpy_ellipsoid(3)
    a, b = tmp_path / "a.obj", tmp_path / "b.obj"
    write_obj(a, mesh)
    write_obj(b, mesh.with_vertices(mesh.vertices * [1.0, 1.3, 0.8]))
    out_csv = tmp_path / "curve.csv"
    assert main(["eval", str(a), str(b), "--refs", "fps:12", "--k", "40", "--geodesic", "none",
                 "--csv", str(out_csv)]) == 0
    out = capsys.readouterr().out
    assert "own 12" in out and "union" in out and "WKS vs HKS at 1 %" in out
    with open(out_csv) as table:
        measures = {r["measure"] for r in csv.DictReader(table)}
    assert measures == {"hit_rate", "hit_rate_own"}


def test_eval_command_bad_ground_truth_exits_2(tmp_path, capsys):
    mesh = bumpy_ellipsoid(2)
    a = tmp_path / "a.obj"
    write_obj(a, mesh)
    gt = tmp_path / "gt.txt"
    gt.write_text("0\n1\n")
    assert main(["eval", str(a), str(a), "--gt", str(gt), "--k", "20"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wksviewer: error: ") and str(gt) in err
    assert f"but the mesh has {mesh.n_vertices} vertices" in err and "Traceback" not in err


def test_eval_command_unequal_meshes_need_a_map(tmp_path, capsys):
    a, b = tmp_path / "a.obj", tmp_path / "b.obj"
    write_obj(a, bumpy_ellipsoid(2))
    write_obj(b, bumpy_ellipsoid(3))
    assert main(["eval", str(a), str(b), "--k", "20"]) == 2
    assert "equal vertex counts" in capsys.readouterr().err


def test_eval_command_rejects_bad_options(tmp_path, capsys):
    a = tmp_path / "a.obj"
    write_obj(a, bumpy_ellipsoid(2))
    assert main(["eval", str(a), str(a), "--descriptors", "wks,foo"]) == 2
    assert "unknown kind foo" in capsys.readouterr().err
    assert main(["eval", str(a), str(a), "--refs", "some"]) == 2
    assert "--refs" in capsys.readouterr().err
    assert main(["eval", str(a), str(a), "--margin", "-1"]) == 2
    assert "--margin must be a number from 0 to 10" in capsys.readouterr().err
    assert main(["eval", str(a), str(a), "--plot", str(tmp_path / "nope" / "x.png")]) == 2
    assert "does not exist" in capsys.readouterr().err


def plain_ranks(values_a, values_b, references, truth, metric, delta, usable):
    """Ranks and best matches written plainly with numpy and the core's rank convention."""
    ranks, best = [], []
    for a in references:
        d = feature_distance(metric, values_a[a], values_b, delta)
        d[~usable] = np.inf
        targets = truth.targets(int(a))
        t = min(targets, key=lambda j: (d[j], j))
        ranks.append(rank_of(d, t))
        best.append(int(np.argmin(d)))
    return np.array(ranks), np.array(best)


def test_parallel_kernel_agrees_with_plain_numpy():
    rng = np.random.default_rng(8)
    values_a = rng.integers(1, 4, size=(40, 3)).astype(float)  # positive, with ties
    values_b = rng.integers(1, 4, size=(90, 3)).astype(float)
    truth = Correspondence(rng.integers(-1, 40, size=90), 40)
    refs = np.flatnonzero(truth.has_target)
    usable = rng.random(90) > 0.1
    for metric in ("wks", "l2"):
        fast = match_ranks(values_a, values_b, refs, truth, metric, 0.3, usable_b=usable)
        plain = plain_ranks(values_a, values_b, refs, truth, metric, 0.3, usable)
        assert (fast[0] == plain[0]).all() and (fast[1] == plain[1]).all()
