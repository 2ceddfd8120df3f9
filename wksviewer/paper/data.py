"""Which meshes each figure uses: the bundled demo critter, or a folder of shapes in poses.

A :class:`Shape` is one articulated shape in several poses that share one vertex order (vertex
i of one pose is vertex i of every other: the ground truth is the identity), as in
``../shared/data`` (``samba/``, ``cat-poses/``, …: one folder per shape, one file per pose).
A :class:`DataSet` gives the figures their roles:

* ``single`` (Figs. 1 and 2): one shape, its first pose. For a folder, the one whose name
  says ``cat`` (the paper's Fig. 1 is Schrödinger's cat), else the ``pair`` shape.
* ``pair`` (Figs. 4–8): the shape whose first pose is the reference and whose other poses are
  the deformed copies. For a folder, the one whose name says ``samba`` (Vlasic et al.'s
  performance capture, the data set of the paper's Fig. 8 left), else the one with most poses.
* ``poses`` (Fig. 3): up to four shapes, the ``pair`` shape first.

The demo is the bundled pair (``assets/demo``: poses A and B) and four more poses of the same
critter made by the demo's own code (:func:`demo_pose`), so that Fig. 3 has several poses and
Fig. 5 a reference frame and two others. They share the files' vertex order: the rest mesh posed
as A reproduces the file bit for bit (checked when they are made).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Optional

import numpy as np

from ..core.mesh import Mesh
from ..core.meshio import READ_FORMATS

__all__ = ["Pose", "Shape", "DataSet", "DataError", "demo_dataset", "folder_dataset",
           "demo_pose", "DEMO_EXTRA_POSES", "MAX_SHAPES"]

#: Fig. 3 shows at most this many shapes (the paper shows four).
MAX_SHAPES = 4

# More poses of the demo critter, in the joint-rotation form of wksviewer.core.demo.POSES
# (axis, degrees about each bone's head in its parent's frame; z swings a leg forward).
DEMO_EXTRA_POSES = {
    "c": {  # sitting up: hind legs folded forward, head raised, tail to the side
        "hind_l0": ((0, 0, 1), 35), "hind_l1": ((0, 0, 1), -40),
        "hind_r0": ((0, 0, 1), 30), "hind_r1": ((0, 0, 1), -35),
        "neck0": ((0, 0, 1), 18), "tail0": ((0, 1, 0), 28), "tail1": ((0, 1, 0), 18),
    },
    "d": {  # stretching: front legs forward, hind legs back, head low, tail up
        "fore_l0": ((0, 0, 1), 32), "fore_r0": ((0, 0, 1), 28),
        "hind_l0": ((0, 0, 1), -30), "hind_r0": ((0, 0, 1), -26),
        "neck0": ((0, 0, 1), -24), "tail0": ((0, 0, 1), 22), "tail1": ((0, 0, 1), 15),
    },
    "e": {  # turning the other way: body and head to the right, a right paw raised
        "spine1": ((0, 1, 0), -20), "neck0": ((0, 1, 0), -32),
        "fore_r0": ((0, 0, 1), 42), "fore_r1": ((0, 0, 1), -50),
        "tail0": ((0, 1, 0), 32), "tail1": ((0, 1, 0), 24),
    },
    "f": {  # curled tail, head down, ears back, a hind leg out to the side
        "tail0": ((0, 0, 1), 28), "tail1": ((0, 0, 1), 28), "tail2": ((0, 0, 1), 26),
        "head0": ((0, 0, 1), -22), "ear_l0": ((0, 0, 1), -25), "ear_r0": ((0, 0, 1), -25),
        "hind_l0": ((1, 0, 0), 18), "fore_l0": ((0, 0, 1), -12),
    },
}


class DataError(ValueError):
    """A data folder the figures cannot use (the message names it and says why)."""


@dataclass(frozen=True)
class Pose:
    """One pose of a shape: a mesh file, or a pose of the demo critter made in code."""

    label: str
    path: Optional[Path] = None
    demo_key: Optional[str] = None


@dataclass(frozen=True)
class Shape:
    """An articulated shape in poses that share one vertex order.

    Attributes
    ----------
    name : str
    poses : tuple of Pose
        The first is the reference.
    partner : int or None
        The pose the pair figures (4, 6, 7, 8 left) compare the reference with; None: the pose
        farthest from the reference (:meth:`~.workbench.Workbench.others`).
    folder : Path or None
    """

    name: str
    poses: tuple
    partner: Optional[int] = None
    folder: Optional[Path] = None


@dataclass(frozen=True)
class DataSet:
    """The shapes the figures use, by role (see the module docstring)."""

    key: str
    title: str
    single: Shape
    pair: Shape
    poses: tuple

    @property
    def shapes(self) -> tuple:
        """Every shape once, in the order of the roles."""
        seen: dict[str, Shape] = {}
        for shape in (self.pair, self.single, *self.poses):
            seen.setdefault(shape.name, shape)
        return tuple(seen.values())


def demo_dataset() -> DataSet:
    """The bundled pair (poses A and B) and the four extra poses of :data:`DEMO_EXTRA_POSES`."""
    from ..core.demo import demo_files

    a, b = demo_files()
    poses = (Pose(f"{a.name} (A)", path=a), Pose(f"{b.name} (B)", path=b)) + tuple(
        Pose(f"critter pose {key} (made by the demo's code)", demo_key=key)
        for key in DEMO_EXTRA_POSES)
    critter = Shape("critter (the bundled demo)", poses, partner=1, folder=a.parent)
    return DataSet("demo", "the bundled demo critter", critter, critter, (critter,))


def _natural(path: Path):
    """Sort key: ``2.obj`` before ``10.obj``."""
    return [int(part) if part.isdigit() else part.lower()
            for part in re.split(r"(\d+)", path.name)]


def _shape_folder(folder: Path) -> Optional[Shape]:
    files = sorted((p for p in folder.iterdir()
                    if p.is_file() and p.suffix.lower() in READ_FORMATS), key=_natural)
    if len(files) < 2:
        return None
    return Shape(folder.name, tuple(Pose(p.name, path=p) for p in files), folder=folder)


def folder_dataset(folder) -> DataSet:
    """The shapes of ``folder``: each sub-folder with two or more mesh files is one shape in
    poses (files sorted by name, numbers by value).

    Raises
    ------
    DataError
        ``folder`` is not a folder or holds no such sub-folder.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise DataError(f"{folder}: is not a folder (--data wants a folder of shape folders, "
                        "each holding two or more poses with one vertex order)")
    shapes = [s for s in (_shape_folder(p) for p in sorted(folder.iterdir(), key=_natural)
                          if p.is_dir() and not p.name.startswith(".")) if s is not None]
    if not shapes:
        raise DataError(f"{folder}: holds no folder with two or more mesh files "
                        f"({', '.join(READ_FORMATS)}); expected one folder per shape, one file "
                        "per pose, all poses of a shape in one vertex order")

    def named(word: str) -> Optional[Shape]:
        return next((s for s in shapes if word in s.name.lower()), None)

    pair = named("samba") or max(shapes, key=lambda s: len(s.poses))
    single = named("cat") or pair
    poses = (pair,) + tuple(s for s in shapes if s is not pair)[:MAX_SHAPES - 1]
    return DataSet("data", str(folder), single, pair, poses)


@lru_cache(maxsize=1)
def _demo_rest() -> tuple[np.ndarray, np.ndarray]:
    """The critter's rest mesh, checked against the bundled pose A."""
    from ..core.demo import POSES, demo_files, make_rest_mesh, pose_vertices
    from ..core.meshio import load_mesh

    rest, faces = make_rest_mesh()
    bundled = load_mesh(demo_files()[0])
    posed = pose_vertices(rest, faces, POSES["a"]).astype(np.float32).astype(np.float64)
    if not (np.array_equal(faces, bundled.faces) and np.array_equal(posed, bundled.vertices)):
        raise DataError(f"{demo_files()[0]}: the demo's code no longer makes the bundled pose A "
                        "(regenerate assets/demo with `python -m wksviewer.core.demo`), so its "
                        "extra poses would not share the files' vertex order")
    return rest, faces


def demo_pose(key: str) -> Mesh:
    """The demo critter in pose ``key`` of :data:`DEMO_EXTRA_POSES`, rounded to float32 like
    the bundled files; its vertex order is theirs."""
    from ..core.demo import pose_vertices

    if key not in DEMO_EXTRA_POSES:
        raise KeyError(f"no demo pose {key!r}; choose from {', '.join(DEMO_EXTRA_POSES)}")
    rest, faces = _demo_rest()
    posed = pose_vertices(rest, faces, DEMO_EXTRA_POSES[key]).astype(np.float32)
    return Mesh(posed.astype(np.float64), faces, name=f"critter-pose-{key}")
