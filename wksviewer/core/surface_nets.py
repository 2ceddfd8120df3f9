"""Meshing a sampled implicit function: naive surface nets (quads of the zero level set), the
quads split into triangles, Delaunay edge flips, the largest component, and the check that the
result is a closed manifold (one fan of faces at every vertex). The demo critter is made with it.
"""

from __future__ import annotations

import numpy as np

from .mesh import unique_edges

__all__ = ["surface_nets", "triangulate_quads", "flip_edges", "largest_component",
           "fans_per_vertex"]


def surface_nets(values: np.ndarray, origin: np.ndarray, spacing: float):
    """Quads of the zero level set of a sampled function (naive surface nets).

    One vertex per grid cell that the surface crosses (the mean of its edge crossings), one
    quad per grid edge with a sign change, oriented so that the normal points to positive
    values (outside). Unlike marching cubes this puts vertices about one cell apart, so there
    are no tiny triangles to clean up.

    Returns
    -------
    vertices : (n, 3) float64
    quads : (q, 4) int64
    """
    inside = values < 0
    nx, ny, nz = values.shape
    # crossings on the grid edges along each axis: (count, 3) sums per cell
    sums = np.zeros((nx - 1, ny - 1, nz - 1, 3))
    counts = np.zeros((nx - 1, ny - 1, nz - 1))
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1)
    for axis in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis] = slice(0, -1)
        hi[axis] = slice(1, None)
        v0, v1 = values[tuple(lo)], values[tuple(hi)]
        crossing = (v0 < 0) != (v1 < 0)
        t = np.where(crossing, v0 / np.where(crossing, v0 - v1, 1.0), 0.0)
        position = grid[tuple(lo)].astype(float)
        position[..., axis] += t
        # an edge along `axis` touches the cells offset by 0 or -1 in the two other axes
        others = [a for a in range(3) if a != axis]
        for da in (0, 1):
            for db in (0, 1):
                cell = [slice(None)] * 3
                edge = [slice(None)] * 3
                for other, d in zip(others, (da, db)):
                    n_other = values.shape[other]
                    # edge index j touches cells j-1 and j
                    cell[other] = slice(0, n_other - 1) if d == 0 else slice(0, n_other - 1)
                    edge[other] = slice(0, n_other - 1) if d == 0 else slice(1, n_other)
                cell[axis] = slice(None)
                edge[axis] = slice(None)
                mask = crossing[tuple(edge)]
                sums[tuple(cell)] += np.where(mask[..., None], position[tuple(edge)], 0.0)
                counts[tuple(cell)] += mask
    active = counts > 0
    index = -np.ones(active.shape, dtype=np.int64)
    index[active] = np.arange(int(active.sum()))
    vertices = origin + spacing * (sums[active] / counts[active][:, None])

    quads = []
    for axis in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis] = slice(0, -1)
        hi[axis] = slice(1, None)
        v0 = values[tuple(lo)]
        crossing = (v0 < 0) != (values[tuple(hi)] < 0)
        a, b = [x for x in range(3) if x != axis]
        if axis == 1:  # keep (a, b) a right-handed pair with the edge axis: (z, x) for y
            a, b = b, a
        e = np.argwhere(crossing)
        # cells around the edge need the edge strictly inside the grid in axes a and b
        keep = (e[:, a] >= 1) & (e[:, b] >= 1) & (e[:, a] <= values.shape[a] - 2) \
            & (e[:, b] <= values.shape[b] - 2)
        e = e[keep]
        corners = []
        for da, db in ((-1, -1), (0, -1), (0, 0), (-1, 0)):  # counter-clockwise in (a, b)
            c = e.copy()
            c[:, a] += da
            c[:, b] += db
            corners.append(index[c[:, 0], c[:, 1], c[:, 2]])
        quad = np.stack(corners, axis=1)
        flip = v0[e[:, 0], e[:, 1], e[:, 2]] >= 0  # outside at the lower end: normal points down
        quad[flip] = quad[flip][:, ::-1]
        quads.append(quad)
    return vertices, np.concatenate(quads)


def triangulate_quads(vertices: np.ndarray, quads: np.ndarray) -> np.ndarray:
    """Split each quad along its shorter diagonal."""
    p = vertices[quads]
    d02 = np.linalg.norm(p[:, 0] - p[:, 2], axis=1)
    d13 = np.linalg.norm(p[:, 1] - p[:, 3], axis=1)
    short02 = d02 <= d13
    first = np.where(short02[:, None], quads[:, [0, 1, 2]], quads[:, [0, 1, 3]])
    second = np.where(short02[:, None], quads[:, [0, 2, 3]], quads[:, [1, 2, 3]])
    return np.stack([first, second], axis=1).reshape(-1, 3)


def flip_edges(vertices: np.ndarray, faces: np.ndarray, passes: int = 6) -> np.ndarray:
    """Delaunay edge flips: flip an edge whose two opposite angles sum to more than π, unless
    the flip would duplicate an existing edge or fold the surface. Removes the obtuse pairs
    left by splitting quads."""
    faces = faces.copy()
    for _ in range(passes):
        directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
        opposite = np.concatenate([faces[:, 2], faces[:, 0], faces[:, 1]])
        face_of = np.tile(np.arange(len(faces)), 3)
        p_u, p_v, p_w = vertices[directed[:, 0]], vertices[directed[:, 1]], vertices[opposite]
        a, b = p_u - p_w, p_v - p_w
        angle = np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), (a * b).sum(axis=1))
        key = np.minimum(directed[:, 0], directed[:, 1]) * len(vertices) \
            + np.maximum(directed[:, 0], directed[:, 1])
        order = np.argsort(key, kind="stable")
        key_sorted = key[order]
        # pairs of half-edges of one edge sit next to each other after sorting
        pair = np.flatnonzero((key_sorted[1:] == key_sorted[:-1]))
        first, second = order[pair], order[pair + 1]
        candidates = np.flatnonzero(angle[first] + angle[second] > np.pi + 1e-9)
        candidates = candidates[np.argsort(-(angle[first] + angle[second])[candidates],
                                           kind="stable")]
        existing = set(key.tolist())
        touched = np.zeros(len(faces), dtype=bool)
        flipped = 0
        for c in candidates.tolist():
            h0, h1 = first[c], second[c]
            f0, f1 = face_of[h0], face_of[h1]
            if touched[f0] or touched[f1] or f0 == f1:
                continue
            s, t = directed[h0]          # f0 = (s, t, w0) in its own orientation
            w0, w1 = opposite[h0], opposite[h1]
            new_key = min(w0, w1) * len(vertices) + max(w0, w1)
            if new_key in existing:
                continue
            new0, new1 = (w0, s, w1), (w0, w1, t)
            n_old = np.cross(vertices[t] - vertices[s], vertices[w0] - vertices[s])
            n0 = np.cross(vertices[s] - vertices[w0], vertices[w1] - vertices[w0])
            n1 = np.cross(vertices[w1] - vertices[w0], vertices[t] - vertices[w0])
            if n0 @ n_old <= 0 or n1 @ n_old <= 0:
                continue
            faces[f0], faces[f1] = new0, new1
            touched[[f0, f1]] = True
            existing.add(new_key)
            flipped += 1
        if not flipped:
            break
    return faces


def largest_component(vertices: np.ndarray, faces: np.ndarray):
    n = vertices.shape[0]
    edges = unique_edges(faces, n)
    import scipy.sparse as sp  # SciPy loads where it is used (see core/mesh.py)
    from scipy.sparse.csgraph import connected_components

    graph = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    keep_label = np.bincount(labels[faces[:, 0]]).argmax()
    keep = labels == keep_label
    remap = -np.ones(n, dtype=np.int64)
    remap[keep] = np.arange(int(keep.sum()))
    faces = remap[faces[keep[faces[:, 0]]]]
    return vertices[keep], faces


def fans_per_vertex(n: int, faces: np.ndarray) -> np.ndarray | None:
    """How many fans of faces meet at each vertex, or None if some edge is not shared by
    exactly two consistently oriented faces. A closed manifold has one fan at every vertex."""
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    key = directed[:, 0] * n + directed[:, 1]
    twin_key = directed[:, 1] * n + directed[:, 0]
    order = np.argsort(key)
    if np.unique(key).size != key.size:
        return None
    position = np.searchsorted(key[order], twin_key)
    position = np.minimum(position, key.size - 1)
    if (key[order][position] != twin_key).any():
        return None
    twin = order[position]
    m = len(faces)
    # half-edge h = (v -> a) of face f; the face's previous half-edge ends at v, and its twin
    # starts at v: the next half-edge around v
    previous = (np.arange(3 * m) + 2 * m) % (3 * m)
    next_around = twin[previous]
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    graph = sp.coo_matrix((np.ones(3 * m), (np.arange(3 * m), next_around)), shape=(3 * m, 3 * m))
    _, cycle = connected_components(graph, directed=False)
    fans = np.zeros(n, dtype=np.int64)
    first_of_cycle = np.unique(cycle, return_index=True)[1]
    np.add.at(fans, directed[first_of_cycle, 0], 1)
    return fans
