"""A fill-reducing ordering (nested dissection by METIS) for the solver's factorizations."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from typing import Optional

import numpy as np
import pymetis
import scipy.sparse as sp

from ..progress import CancelFn, check_cancel

__all__ = ["fill_reducing_order", "ORDER_IN_CHILD_MIN"]

#: Graphs with at least this many vertices are ordered in a child process when a cancel is
#: asked for: METIS holds the GIL (about 1 s at 150k vertices), so in this process no cancel
#: could be seen meanwhile. Starting the child costs about 0.2 s.
ORDER_IN_CHILD_MIN = 80_000

_ORDER_CHILD = """
import sys
import numpy as np
import pymetis
graph = np.load(sys.argv[1])
order, _ = pymetis.nested_dissection(
    pymetis.CSRAdjacency(graph["indptr"], graph["indices"]), options=pymetis.Options(seed=0))
np.save(sys.argv[2], np.asarray(order, dtype=np.int64))
"""


def fill_reducing_order(matrix: sp.spmatrix, cancel: Optional[CancelFn] = None
                        ) -> Optional[np.ndarray]:
    """A nested-dissection ordering (METIS) of the graph of a symmetric sparse matrix.

    Returns ``order`` with ``matrix[order][:, order]`` the matrix to factorize, or None for a
    graph without edges (SuperLU then orders by minimum degree). On a mesh Laplacian it leaves a
    quarter less fill than SuperLU's minimum degree of AᵀA (measured at 50k vertices:
    2.2 against 2.9 million nonzeros in L), so the factorization is about twice as fast and
    every solve faster; one ordering serves every shift. With ``cancel``, large graphs are
    ordered in a child process that a cancel stops (see ORDER_IN_CHILD_MIN).
    """
    if matrix.shape[0] < 2:
        return None
    graph = sp.csr_matrix(matrix, copy=True)
    graph.setdiag(0)
    graph.eliminate_zeros()
    if graph.nnz == 0:
        return None
    indptr, indices = graph.indptr.astype(np.int32), graph.indices.astype(np.int32)
    if cancel is not None and matrix.shape[0] >= ORDER_IN_CHILD_MIN:
        order = _order_in_child(indptr, indices, cancel)
        if order is not None:
            return order
    order, _ = pymetis.nested_dissection(pymetis.CSRAdjacency(indptr, indices),
                                         options=pymetis.Options(seed=0))
    return np.asarray(order, dtype=np.int64)


def _order_in_child(indptr, indices, cancel: CancelFn) -> Optional[np.ndarray]:
    """METIS in a child Python, polled for ``cancel`` (killed on it); None if the child
    cannot run or fails, so that the caller orders in this process instead."""
    with tempfile.TemporaryDirectory(prefix="wksviewer-order-") as folder:
        graph, result = os.path.join(folder, "graph.npz"), os.path.join(folder, "order.npy")
        np.savez(graph, indptr=indptr, indices=indices)
        try:
            child = subprocess.Popen([sys.executable, "-c", _ORDER_CHILD, graph, result],
                                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
        except OSError:
            return None
        try:
            while child.poll() is None:
                check_cancel(cancel)
                try:
                    child.wait(timeout=0.05)
                except subprocess.TimeoutExpired:
                    pass
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
        if child.returncode != 0 or not os.path.exists(result):
            return None
        order = np.load(result)
    if order.shape != (indptr.size - 1,):
        return None
    return order
