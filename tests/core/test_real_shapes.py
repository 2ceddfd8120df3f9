"""The real research meshes of ../shared/data (skipped where the folder is absent)."""

from __future__ import annotations

import numpy as np

from wksviewer.core import compute_descriptors, compute_spectrum, load_mesh


def test_samba_wks_finds_true_vertex_within_one_percent(shared_data):
    a = load_mesh(shared_data / "samba" / "mesh_0000.obj")
    b = load_mesh(shared_data / "samba" / "mesh_0100.obj")
    assert a.n_vertices == b.n_vertices == 9971
    np.testing.assert_array_equal(a.faces, b.faces)
    spectra = [compute_spectrum(m, 300) for m in (a, b)]
    descriptors = compute_descriptors(spectra, "wks")
    rng = np.random.default_rng(0)
    references = rng.choice(a.n_vertices, 500, replace=False)
    within = int(0.01 * b.n_vertices)
    hits = 0
    for vertex in references:
        best, _ = descriptors.matches(0, int(vertex), within)
        hits += int(vertex in best)
    rate = hits / len(references)
    print(f"samba 0 vs 100: WKS hit rate within 1 % = {rate:.1%}")
    assert rate >= 0.5
