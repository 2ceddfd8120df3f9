"""``wksviewer cache``: show, clear, prune; other files in the folder stay."""

from __future__ import annotations

import os

from wksviewer.cli import main
from wksviewer.core import compute_spectrum
from wksviewer.core.cache import cache_files
from wksviewer.core.shapes import bumpy_ellipsoid


def test_cache_command_shows_prunes_and_clears(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("WKSVIEWER_CACHE_LIMIT", "none")
    for seed in range(3):
        compute_spectrum(bumpy_ellipsoid(2, seed=seed), 8)
    (tmp_path / "readme.txt").write_text("not the cache's")
    rows = cache_files()
    for i, (path, _, _) in enumerate(rows):
        os.utime(path, (1_000_000 + i, 1_000_000 + i))
    size = rows[0][1]
    assert main(["cache"]) == 0
    out = capsys.readouterr().out
    assert "3 spectra" in out and str(tmp_path) in out and "(no cap)" in out
    assert "1 other file left alone" in out
    assert main(["cache", "--prune", "--limit", str(2 * size + size // 2)]) == 0
    captured = capsys.readouterr()
    assert "removed 1 spectrum" in captured.err and "2 spectra" in captured.out
    assert [p for p, _, _ in cache_files()] == [rows[1][0], rows[2][0]]  # the oldest went
    assert main(["cache", "--clear"]) == 0
    captured = capsys.readouterr()
    assert "removed 2 spectra" in captured.err and "0 spectra" in captured.out
    assert (tmp_path / "readme.txt").read_text() == "not the cache's"


def test_cache_command_refuses_a_bad_size(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path))
    assert main(["cache", "--prune", "--limit", "lots"]) == 2
    assert "--limit: 'lots' is not a size" in capsys.readouterr().err
    assert main(["cache", "--limit", "1G"]) == 2
    assert "--limit goes with --prune" in capsys.readouterr().err
