"""Ground truth: one type, one file format (one line per vertex of B: its vertex of A, −1 for
none), one error class whose messages name the file and line."""

from __future__ import annotations

import numpy as np
import pytest

from wksviewer.core.correspondence import Correspondence, CorrespondenceError
from wksviewer.core.mesh import MeshError


def test_correspondence_file_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text("0\n1\nx\n")
    with pytest.raises(CorrespondenceError, match="bad.txt: line 3"):
        Correspondence.read(path, 3, 3).source_of_target
    path.write_text("0\n1\n")
    with pytest.raises(CorrespondenceError) as info:  # n_A = 2 would fit; n_B = 3 lines are due
        Correspondence.read(path, 2, 3)
    assert str(info.value).startswith(str(path))
    assert "holds 2 indices, but the mesh has 3 vertices (one line per vertex of B" in \
        str(info.value)
    path.write_text("0\n1\n3\n")
    with pytest.raises(CorrespondenceError, match="line 3: vertex 3, but the source mesh has only 3"):
        Correspondence.read(path, 3, 3).source_of_target
    path.write_text("0\n-1\n2\n")
    assert Correspondence.read(path, 3, 3).source_of_target.tolist() == [0, -1, 2]
    with pytest.raises(CorrespondenceError, match="missing.txt: no such file"):
        Correspondence.read(tmp_path / "missing.txt", 3, 3).source_of_target


def test_the_inverse_map_takes_the_lowest_index_and_targets_lists_them_all():
    truth = Correspondence(np.array([4, -1, 0, 2, 2]), 6)
    assert truth.target_of_source().tolist() == [2, -1, 3, -1, 0, -1]
    assert truth.targets(2).tolist() == [3, 4] and truth.targets(1).size == 0
    assert truth.has_target.tolist() == [True, False, True, False, True, False]


def test_the_error_is_its_own_class_not_a_mesh_error():
    assert issubclass(CorrespondenceError, ValueError)
    assert not issubclass(CorrespondenceError, MeshError)
    with pytest.raises(CorrespondenceError, match="indices must be −1 or in 0..2"):
        Correspondence(np.array([0, 3]), 3)
