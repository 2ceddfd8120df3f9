"""The bundled demo pair (a four-legged critter in two poses), made in code.

The demo is a four-legged critter with a head, ears and a tail: features of several scales
(body, legs, tail, ears). It is built once as an implicit surface around a skeleton (a
smooth union of tapered capsules), meshed by surface nets on a regular grid, relaxed so that
the triangles are close to equilateral (the cotangent Laplacian suffers from slivers), and
then posed twice by linear blend skinning with smooth weights. Both poses share one
connectivity and one vertex order, so vertex ``i`` of pose A corresponds to vertex ``i`` of
pose B: the true correspondence is the identity. Skinning bends the surface at the joints and
barely stretches it elsewhere, so the pair is close to isometric.

Everything is deterministic (no random numbers) and vertex coordinates are rounded to float32,
the precision of the PLY files, so :func:`make_demo_pair` and the files under
``assets/demo/`` hold the same numbers and hence the same :attr:`Mesh.hash`.

Regenerate the files with ``python -m wksviewer.core.demo --out assets/demo``.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .mesh import Mesh, unique_edges
from .surface_nets import (fans_per_vertex, flip_edges, largest_component, surface_nets,
                           triangulate_quads)
from .meshio import load_mesh, write_mesh

__all__ = ["demo_files", "make_demo_pair", "make_rest_mesh", "write_ply", "DEMO_NAMES"]

#: File names of the demo pair under ``assets/demo``.
DEMO_NAMES = ("critter-pose-a.ply", "critter-pose-b.ply")

#: Grid spacing of the surface-nets meshing (model units; the critter is about 3.4 long).
GRID_SPACING = 0.035
#: Tangential relaxation sweeps after meshing.
RELAX_ITERATIONS = 30


def assets_dir() -> Path:
    """``assets/demo`` of the repository (beside the ``wksviewer`` package)."""
    return Path(__file__).resolve().parents[2] / "assets" / "demo"


def demo_files() -> tuple[Path, Path]:
    """The two shipped demo meshes (pose A, pose B), PLY files with one shared vertex order.

    Raises
    ------
    FileNotFoundError
        When the files are missing (a checkout without ``assets/``), with the command that
        regenerates them.
    """
    folder = assets_dir()
    paths = tuple(folder / name for name in DEMO_NAMES)
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"{missing[0]}: the bundled demo mesh is missing; regenerate it "
                                f"with `python -m wksviewer.core.demo --out {folder}`")
    return paths  # type: ignore[return-value]


# ---------------------------------------------------------------------------- the skeleton

@dataclass(frozen=True)
class Bone:
    """One segment of the skeleton: a tapered capsule and a joint for skinning.

    ``head`` is the joint the bone rotates about (nearer the body), ``tail`` its far end;
    the capsule's radius goes linearly from ``radius_head`` to ``radius_tail``.
    """

    name: str
    parent: str | None
    head: tuple[float, float, float]
    tail: tuple[float, float, float]
    radius_head: float
    radius_tail: float
    chain: str  # bones of one chain are joined with a small blend, chains with a larger one


def _chain(name, parent, points, radii, chain=None):
    """Bones along a polyline, each the child of the previous one."""
    bones = []
    for i in range(len(points) - 1):
        bone_name = f"{name}{i}"
        bones.append(Bone(bone_name, parent, tuple(points[i]), tuple(points[i + 1]),
                          radii[i], radii[i + 1], chain or name))
        parent = bone_name
    return bones


def _skeleton() -> list[Bone]:
    # x forward, y up, z to the critter's left; the feet stand on y = 0.
    bones = []
    bones += _chain("spine", None, [(-0.78, 1.00, 0.0), (-0.05, 1.03, 0.0), (0.62, 1.08, 0.0)],
                    [0.29, 0.33, 0.32])
    bones += _chain("neck", "spine1", [(0.62, 1.12, 0.0), (0.88, 1.50, 0.0)], [0.19, 0.14])
    bones += _chain("head", "neck0", [(0.88, 1.56, 0.0), (1.30, 1.44, 0.0)], [0.20, 0.095])
    for side, z in (("l", 1.0), ("r", -1.0)):
        bones += _chain(f"ear_{side}", "head0", [(0.93, 1.68, 0.08 * z), (0.84, 1.90, 0.15 * z)],
                        [0.065, 0.05])
        bones += _chain(f"fore_{side}", "spine1",
                        [(0.48, 0.92, 0.18 * z), (0.53, 0.52, 0.20 * z), (0.48, 0.12, 0.20 * z),
                         (0.60, 0.075, 0.20 * z)], [0.125, 0.085, 0.07, 0.065])
        bones += _chain(f"hind_{side}", "spine0",
                        [(-0.58, 0.92, 0.18 * z), (-0.40, 0.55, 0.20 * z), (-0.56, 0.12, 0.20 * z),
                         (-0.44, 0.075, 0.20 * z)], [0.15, 0.095, 0.072, 0.065])
    bones += _chain("tail", "spine0",
                    [(-0.98, 1.05, 0.0), (-1.32, 1.16, 0.0), (-1.62, 1.36, 0.0), (-1.82, 1.63, 0.0),
                     (-1.90, 1.92, 0.0)], [0.095, 0.085, 0.075, 0.065, 0.058])
    return bones


#: Blend radius between consecutive capsules of one chain: rounds the inner crease at a joint.
_JOINT_BLEND = 0.03
#: Blend radius of the smooth union of each chain with the rest (model units).
_BLEND = {"neck": 0.10, "head": 0.08, "ear_l": 0.04, "ear_r": 0.04, "fore_l": 0.10,
          "fore_r": 0.10, "hind_l": 0.12, "hind_r": 0.12, "tail": 0.08}


def _segment_distance(points: np.ndarray, bone: Bone) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each point to the bone's axis segment, and the parameter t ∈ [0, 1]."""
    a = np.asarray(bone.head)
    b = np.asarray(bone.tail)
    ab = b - a
    t = np.clip((points - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(points - a - t[:, None] * ab, axis=1), t


def _field(points: np.ndarray, bones: list[Bone]) -> np.ndarray:
    """Signed implicit function, negative inside, roughly a distance near the surface.

    Each chain is a smooth minimum of its tapered capsules (a tube around a polyline);
    chains join the body with a polynomial smooth minimum, so junctions are filleted.
    """
    chains: dict[str, np.ndarray] = {}
    for bone in bones:
        distance, t = _segment_distance(points, bone)
        value = distance - (bone.radius_head + t * (bone.radius_tail - bone.radius_head))
        chains[bone.chain] = (value if bone.chain not in chains
                              else _smooth_min(chains[bone.chain], value, _JOINT_BLEND))
    result = chains.pop("spine")
    for name, value in chains.items():
        result = _smooth_min(result, value, _BLEND[name])
    return result


def _smooth_min(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum: equals min(a, b) where they differ by more than k."""
    mix = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b * (1 - mix) + a * mix - k * mix * (1 - mix)


def _value_and_gradient(points: np.ndarray, bones: list[Bone], step: float = 1e-5):
    """The field (n,) and its gradient (n, 3) by forward differences."""
    value = _field(points, bones)
    gradient = np.empty_like(points)
    for axis in range(3):
        moved = points.copy()
        moved[:, axis] += step
        gradient[:, axis] = (_field(moved, bones) - value) / step
    return value, gradient


def _project(points: np.ndarray, bones: list[Bone], steps: int = 3) -> np.ndarray:
    """Newton steps onto the zero level set along the gradient."""
    for _ in range(steps):
        value, grad = _value_and_gradient(points, bones)
        points = points - (value / np.maximum((grad ** 2).sum(axis=1), 1e-12))[:, None] * grad
    return points


# ---------------------------------------------------------------------------- relaxing

def _neighbours(n: int, faces: np.ndarray):
    """CSR adjacency (indptr, indices) of the triangles' edges, neighbours ascending."""
    edges = unique_edges(faces, n)
    both = np.concatenate([edges, edges[:, ::-1]])
    order = np.lexsort((both[:, 1], both[:, 0]))
    both = both[order]
    indptr = np.searchsorted(both[:, 0], np.arange(n + 1))
    return indptr, both[:, 1]


def _relax(vertices: np.ndarray, faces: np.ndarray, bones: list[Bone],
           iterations: int) -> np.ndarray:
    """Tangential umbrella smoothing, reprojected onto the implicit surface after each sweep.

    Moving each vertex towards its neighbours' mean within the tangent plane evens out the
    spacing (and hence the triangle shapes) without shrinking the shape.
    """
    n = vertices.shape[0]
    indptr, indices = _neighbours(n, faces)
    degree = np.diff(indptr)
    owner = np.repeat(np.arange(n), degree)
    for _ in range(iterations):
        mean = np.zeros_like(vertices)
        np.add.at(mean, owner, vertices[indices])
        mean /= degree[:, None]
        value, normal = _value_and_gradient(vertices, bones)
        squared = np.maximum((normal ** 2).sum(axis=1, keepdims=True), 1e-12)
        move = mean - vertices
        move -= (move * normal).sum(axis=1, keepdims=True) / squared * normal
        # a Newton step back to the surface with the same gradient: the move is tangential,
        # so the gradient there is nearly the same
        vertices = vertices + 0.6 * move - value[:, None] / squared * normal
    return _project(vertices, bones, steps=3)


#: Grid frames tried in turn: (rotation axis, degrees, offset in cells). A grid plane that grazes
#: the surface can leave an ambiguous (saddle) cell face and so a non-manifold edge. A grid
#: turned away from the model's axes keeps tubes from lying along grid planes (which makes
#: grazing lines rather than points), and the first frame that gives a closed manifold sphere
#: is taken. The list is fixed, so the choice is deterministic.
_GRID_FRAMES = (((3, 1, 2), 17.0, 0.0), ((1, 1, 1), 31.0, 0.0), ((1, 2, 3), 23.0, 0.25),
                ((2, -1, 3), 13.0, 0.25), ((3, 1, 2), 17.0, 0.25), ((1, 1, 1), 31.0, 0.25))
#: The box the critter fits in (model units, world frame).
_BOUNDS = (np.array([-2.10, -0.12, -0.55]), np.array([1.55, 2.15, 0.55]))


def make_rest_mesh(spacing: float = GRID_SPACING, iterations: int = RELAX_ITERATIONS):
    """The critter in its rest pose: (vertices (n, 3) float64, faces (m, 3) int64).

    Raises
    ------
    RuntimeError
        If no grid frame gives a closed manifold surface of genus zero.
    """
    bones = _skeleton()
    low_world, high_world = _BOUNDS
    corners = np.array([[x, y, z] for x in (low_world[0], high_world[0])
                        for y in (low_world[1], high_world[1])
                        for z in (low_world[2], high_world[2])])
    for axis, degrees, offset in _GRID_FRAMES:
        rotation = _rotation(axis, degrees)  # grid coordinates g, world coordinates rotation @ g
        in_grid = corners @ rotation
        low = in_grid.min(axis=0) - (1 + offset) * spacing
        high = in_grid.max(axis=0) + spacing
        shape = np.ceil((high - low) / spacing).astype(int) + 1
        axes = [low[i] + spacing * np.arange(shape[i]) for i in range(3)]
        points = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        values = _field(points @ rotation.T, bones).reshape(shape)
        vertices, quads = surface_nets(values, low, spacing)
        vertices = vertices @ rotation.T
        faces = triangulate_quads(vertices, quads)
        vertices, faces = largest_component(vertices, faces)
        fans = fans_per_vertex(len(vertices), faces)
        n_edges = 3 * len(faces) // 2
        if fans is None or (fans != 1).any() or len(vertices) - n_edges + len(faces) != 2:
            continue
        vertices = _relax(vertices, faces, bones, iterations)
        faces = flip_edges(vertices, faces)
        return vertices, faces
    raise RuntimeError("surface nets gave no closed manifold sphere in any grid frame")


# ---------------------------------------------------------------------------- skinning

def _rotation(axis, degrees: float) -> np.ndarray:
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    angle = np.radians(degrees)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


# Joint rotations (axis, degrees) about each bone's head, in its parent's frame. z turns a limb
# forward/back (positive lifts a front paw forward), y turns left/right, x rolls sideways.
POSES = {
    "a": {  # a walking stride, head a little down, tail up
        "fore_l0": ((0, 0, 1), 18), "fore_l1": ((0, 0, 1), -12),
        "fore_r0": ((0, 0, 1), -14),
        "hind_l0": ((0, 0, 1), -16),
        "hind_r0": ((0, 0, 1), 14), "hind_r1": ((0, 0, 1), 10),
        "neck0": ((0, 0, 1), -10),
        "tail0": ((0, 0, 1), -12), "tail1": ((0, 0, 1), -8),
    },
    "b": {  # body bent sideways, head turned, a front paw raised, tail curled to the side
        "spine1": ((0, 1, 0), 22),
        "neck0": ((0, 1, 0), 30), "head0": ((0, 0, 1), 18),
        "fore_l0": ((0, 0, 1), 55), "fore_l1": ((0, 0, 1), -70), "fore_l2": ((0, 0, 1), -25),
        "fore_r0": ((0, 0, 1), -8),
        "hind_l0": ((0, 0, 1), 22), "hind_l1": ((0, 0, 1), -18),
        "hind_r0": ((0, 0, 1), -20),
        "tail0": ((0, 1, 0), -30), "tail1": ((0, 1, 0), -30), "tail2": ((0, 1, 0), -28),
        "tail3": ((0, 1, 0), -25),
        "ear_l0": ((1, 0, 0), 20), "ear_r0": ((1, 0, 0), -20),
    },
}


def _bone_transforms(bones: list[Bone], pose: dict) -> dict[str, np.ndarray]:
    """World 4×4 transform of each bone: its parent's, then a rotation about its head."""
    transforms: dict[str, np.ndarray] = {}
    for bone in bones:  # parents come before children in _skeleton()
        parent = transforms[bone.parent] if bone.parent else np.eye(4)
        local = np.eye(4)
        if bone.name in pose:
            axis, degrees = pose[bone.name]
            rotation = _rotation(axis, degrees)
            head = np.asarray(bone.head)
            local[:3, :3] = rotation
            local[:3, 3] = head - rotation @ head
        transforms[bone.name] = parent @ local
    return transforms


#: Diffusion time (model units², the critter's area is about 7) that smooths the skinning
#: weights along the surface: transitions about sqrt(t) ≈ 0.14 wide at every joint.
SKINNING_DIFFUSION = 0.02


def skinning_weights(vertices: np.ndarray, faces: np.ndarray, bones: list[Bone],
                     power: float = 8.0, diffusion: float = SKINNING_DIFFUSION) -> np.ndarray:
    """Smooth skinning weights (n, B), rows summing to one.

    First inverse powers of each vertex's distance to each bone relative to the bone's radius
    there (relative, so the thick body does not pull at the thin limbs), then one implicit heat
    step ``(M + t L) W = M W₀`` on the rest mesh. The heat step spreads each joint's transition
    over the surface, not through space, so a bent joint stretches its edges far less.
    """
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    from .laplacian import cotan_laplacian, lumped_mass

    relative = []
    for bone in bones:
        distance, t = _segment_distance(vertices, bone)
        radius = bone.radius_head + t * (bone.radius_tail - bone.radius_head)
        relative.append(np.maximum(distance / radius, 1e-3))
    relative = np.stack(relative, axis=1)
    # divide by the row minimum first so large powers stay finite
    weights = (relative.min(axis=1, keepdims=True) / relative) ** power
    weights /= weights.sum(axis=1, keepdims=True)
    if diffusion > 0:
        mass = lumped_mass(vertices, faces)
        system = (sp.diags(mass) + diffusion * cotan_laplacian(vertices, faces)).tocsc()
        weights = splu(system).solve(mass[:, None] * weights)
        weights = np.maximum(weights, 0.0)
        weights /= weights.sum(axis=1, keepdims=True)
    return weights


def pose_vertices(vertices: np.ndarray, faces: np.ndarray, pose: dict,
                  bones: list[Bone] | None = None) -> np.ndarray:
    """Linear blend skinning of rest-pose vertices (n, 3) into ``pose``."""
    bones = bones or _skeleton()
    weights = skinning_weights(vertices, faces, bones)
    transforms = _bone_transforms(bones, pose)
    homogeneous = np.hstack([vertices, np.ones((len(vertices), 1))])
    posed = np.zeros_like(vertices)
    for j, bone in enumerate(bones):
        posed += weights[:, j:j + 1] * (homogeneous @ transforms[bone.name].T)[:, :3]
    return posed


def make_demo_pair() -> tuple[Mesh, Mesh]:
    """The critter in poses A and B: one connectivity, identity correspondence.

    Coordinates are rounded to float32 (the files' precision), so these meshes equal the
    shipped files exactly, hash included.
    """
    rest, faces = make_rest_mesh()
    meshes = []
    for key, file_name in zip("ab", DEMO_NAMES):
        posed = pose_vertices(rest, faces, POSES[key]).astype(np.float32).astype(np.float64)
        meshes.append(Mesh(posed, faces, name=file_name))
    return meshes[0], meshes[1]


# ---------------------------------------------------------------------------- files

def write_ply(path, mesh: Mesh) -> Path:
    """The demo's file format: binary little-endian PLY, float32 coordinates, vertex order kept
    (:func:`~wksviewer.core.meshio.write_mesh`)."""
    return write_mesh(path, mesh, float32=True, comment="wksviewer demo (wksviewer.core.demo)")


def write_demo(folder) -> tuple[Path, Path]:
    """Generate the pair and write it as PLY files into ``folder``; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for mesh, name in zip(make_demo_pair(), DEMO_NAMES):
        path = folder / name
        write_ply(path, mesh)
        if not np.array_equal(load_mesh(path).vertices, mesh.vertices):
            raise RuntimeError(f"{path}: did not read back the coordinates that were written")
        paths.append(path)
    return paths[0], paths[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wksviewer.core.demo",
                                     description="Regenerate the bundled demo pair (PLY files).")
    parser.add_argument("--out", default=str(assets_dir()),
                        help="output folder (default: %(default)s)")
    args = parser.parse_args(argv)
    for path in write_demo(args.out):
        mesh = load_mesh(path)
        print(f"wrote {path}: {mesh.n_vertices} vertices, {mesh.n_faces} faces", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
