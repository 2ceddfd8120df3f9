"""Outputs written together (a perturbed mesh and its map, an evaluation's table and plot) are
replaced together: Ctrl-C or an error before the last is written leaves every old file (stranger
F13: a new table beside the old plot)."""

from __future__ import annotations

import os

import pytest

from wksviewer.cli._common import CommandError, write_outputs
from wksviewer.core.files import atomic_write


def _writer(text):
    def write(path):
        with atomic_write(path, "w") as out:
            out.write(text)
    return write


def test_outputs_written_together_are_replaced_together(tmp_path):
    mesh, truth = tmp_path / "p.ply", tmp_path / "p.gt.txt"
    mesh.write_text("old mesh")
    truth.write_text("old map")
    os.chmod(truth, 0o600)

    def interrupted(path):
        raise KeyboardInterrupt  # Ctrl-C while the second is written

    with pytest.raises(KeyboardInterrupt):
        write_outputs([(mesh, _writer("new mesh")), (truth, interrupted)])
    assert mesh.read_text() == "old mesh" and truth.read_text() == "old map"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.gt.txt", "p.ply"]

    def full(path):
        raise OSError(28, "No space left on device")

    with pytest.raises(CommandError, match="p.gt.txt: cannot write"):
        write_outputs([(mesh, _writer("new mesh")), (truth, full)])
    assert mesh.read_text() == "old mesh"
    write_outputs([(mesh, _writer("new mesh")), (truth, _writer("new map"))], report=False)
    assert mesh.read_text() == "new mesh" and truth.read_text() == "new map"
    assert oct(truth.stat().st_mode & 0o777) == "0o600"  # the old file's mode kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.gt.txt", "p.ply"]
