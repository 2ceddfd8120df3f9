"""The command line: descriptors export, one-line errors, exit codes."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import trimesh

from wksviewer.cli import main
from wksviewer.core import compute_descriptors, compute_spectrum, load_mesh

from wksviewer.core.shapes import bumpy_ellipsoid


@pytest.fixture
def pair(tmp_path):
    a = tmp_path / "a.obj"
    b = tmp_path / "b.ply"
    for path, seed in ((a, 0), (b, 2)):
        mesh = bumpy_ellipsoid(3, seed=seed)
        trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(path)
    return a, b


def test_descriptors_two_meshes(pair, tmp_path, capsys):
    out = tmp_path / "out.npz"
    assert main(["descriptors", str(pair[0]), str(pair[1]), "-o", str(out), "--k", "40",
                 "--energies", "50", "--variance", "6"]) == 0
    spectra = [compute_spectrum(load_mesh(p), 40) for p in pair]
    expected = compute_descriptors(spectra, "wks", 50, 6)
    with np.load(out, allow_pickle=False) as data:
        assert data["A"].shape == (642, 50) and data["B"].shape == (642, 50)
        assert data["energies"].shape == (50,)
        np.testing.assert_allclose(data["A"], expected.values[0])
        np.testing.assert_allclose(data["B"], expected.values[1])
        np.testing.assert_allclose(data["energies"], expected.grid.energies)
        assert np.isclose(data["sigma"], expected.grid.sigma)
        np.testing.assert_allclose(data["evals_A"], spectra[0].evals)
        np.testing.assert_allclose(data["evals_B"], spectra[1].evals)
    assert "spectrum a.obj" in capsys.readouterr().err  # the progress bar


def test_descriptors_margin_default_and_paper_text(pair, tmp_path):
    spectra = [compute_spectrum(load_mesh(p), 40) for p in pair]
    log_e1 = np.log(max(s.evals[0] for s in spectra))
    log_en = np.log(min(s.evals[-1] for s in spectra))
    grids = {}
    for name, extra in (("default", []), ("whole", ["--margin", "whole-range"]),
                        ("text", ["--margin", "paper-text"]), ("two", ["--margin", "2"])):
        out = tmp_path / f"{name}.npz"
        assert main(["descriptors", str(pair[0]), str(pair[1]), "-o", str(out), "--k", "40"]
                    + extra) == 0
        with np.load(out) as data:
            grids[name] = (data["energies"], float(data["delta"]), float(data["sigma"]))
    # the default: cell centres over all of [log E_1, log E_N], σ = 7δ
    delta = (log_en - log_e1) / 100
    np.testing.assert_allclose(grids["default"][0], log_e1 + delta * (np.arange(100) + 0.5))
    assert grids["default"][1:] == pytest.approx((delta, 7 * delta))
    np.testing.assert_array_equal(grids["whole"][0], grids["default"][0])
    # the paper's text: log E_1 + 2σ .. log E_N − 2σ
    delta = (log_en - log_e1) / (100 + 4 * 7)
    np.testing.assert_allclose(grids["text"][0],
                               log_e1 + 14 * delta + delta * (np.arange(100) + 0.5))
    np.testing.assert_array_equal(grids["two"][0], grids["text"][0])


def test_descriptors_bad_margin(pair, tmp_path, capsys):
    out = str(tmp_path / "x.npz")
    assert main(["descriptors", str(pair[0]), "-o", out, "--margin", "11"]) == 2
    assert "--margin must be a number from 0 to 10, got 11" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["descriptors", str(pair[0]), "-o", out, "--margin", "paper"])
    assert "expected a number of σ or one of whole-range, paper-text, got 'paper'" in \
        capsys.readouterr().err


def test_descriptors_one_mesh_hks(pair, tmp_path):
    out = tmp_path / "hks.npz"
    assert main(["descriptors", str(pair[0]), "-o", str(out), "--kind", "hks", "--k", "30"]) == 0
    with np.load(out) as data:
        assert "B" not in data and data["A"].shape == (642, 100)
        assert data["times"].shape == (100,)


def test_bad_mesh_is_one_line_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    assert main(["descriptors", str(bad), "-o", str(tmp_path / "x.npz")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"wksviewer: error: {bad}: line 4: vertex index 9, but the file has 3 "
                   "vertices (OBJ counts from 1)"]


def test_missing_file_exit_2_in_a_real_process(tmp_path):
    result = subprocess.run([sys.executable, "-m", "wksviewer", "descriptors",
                             str(tmp_path / "none.ply"), "-o", str(tmp_path / "o.npz")],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert result.stderr.strip() == f"wksviewer: error: {tmp_path / 'none.ply'}: no such file"
    assert "Traceback" not in result.stderr


def test_bad_arguments(pair, tmp_path, capsys):
    assert main(["descriptors", str(pair[0]), "-o", str(tmp_path / "nodir" / "x.npz")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["descriptors", str(pair[0]), "-o", str(tmp_path / "x.npz"), "--k", "0"]) == 2


def test_a_warning_is_one_line_of_ours(pair, tmp_path, capsys, monkeypatch):
    # the eigensolver's fallback warning must not reach the user as Python's warning format
    import warnings

    import wksviewer.core as core
    from wksviewer.core.eigen import CertificationWarning

    original = core.compute_spectrum

    def warning_spectrum(*args, **kwargs):
        warnings.warn(CertificationWarning("the fast eigensolver could not certify its result "
                                           "(test); computing the spectrum with SciPy's eigsh "
                                           "instead"), stacklevel=2)
        return original(*args, **kwargs)

    monkeypatch.setattr(core, "compute_spectrum", warning_spectrum)
    out = tmp_path / "out.npz"
    assert main(["descriptors", str(pair[0]), "-o", str(out), "--k", "20"]) == 0
    err = capsys.readouterr().err
    assert "wksviewer: warning: the fast eigensolver could not certify its result (test)" in err
    assert "CertificationWarning" not in err and "warnings.warn" not in err


def test_a_mistyped_command_is_said_and_opens_no_window(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("wksviewer.cli.run_view", lambda argv: pytest.fail("opened the viewer"))
    assert main(["descripters", "a.obj"]) == 2
    err = capsys.readouterr().err
    assert "descripters: no such command or file (did you mean 'descriptors'?" in err
    assert main(["view"]) == 2 and "view: no such command or file" in capsys.readouterr().err
