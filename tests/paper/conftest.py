"""Small data in the layout of ``../shared/data`` and one reproduction of every figure on it.

The data: ``small-critter/`` (the demo critter meshed on a coarser grid, about 2000 vertices,
in poses a, b, c and d) and ``wavy-torus/`` (a torus in three bends, about 800 vertices); each
folder's files share one vertex order. The run uses 30 eigenpairs to stay quick.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wksviewer.core.demo import POSES, make_rest_mesh, pose_vertices
from wksviewer.core.mesh import Mesh
from wksviewer.core.meshio import write_mesh
from wksviewer.core.shapes import wavy_torus
from wksviewer.paper.data import DEMO_EXTRA_POSES, folder_dataset
from wksviewer.paper.workbench import Settings

#: The tests' settings: 30 eigenpairs, 40 energies.
SMALL = Settings(k=30, n_energies=40)
#: The coarse critter's grid spacing (the demo's is 0.035) and relaxation sweeps.
CRITTER_SPACING = 0.07


def write_small_data(folder: Path) -> Path:
    """Write the two shape folders into ``folder``; returns it."""
    critter = folder / "small-critter"
    critter.mkdir(parents=True)
    rest, faces = make_rest_mesh(spacing=CRITTER_SPACING, iterations=15)
    poses = {"a": POSES["a"], "b": POSES["b"], "c": DEMO_EXTRA_POSES["c"],
             "d": DEMO_EXTRA_POSES["d"]}
    for key, pose in poses.items():
        vertices = pose_vertices(rest, faces, pose)
        write_mesh(critter / f"pose-{key}.ply", Mesh(vertices, faces, name=f"pose-{key}"))
    torus = folder / "wavy-torus"
    torus.mkdir()
    for number, bend in enumerate((0.0, 0.25, 0.5)):
        write_mesh(torus / f"{number + 1}.obj", wavy_torus(800, bend))
    return folder


@pytest.fixture(scope="session")
def small_data(tmp_path_factory) -> Path:
    return write_small_data(tmp_path_factory.mktemp("small-data"))


@pytest.fixture(scope="session")
def small_dataset(small_data):
    return folder_dataset(small_data)


@pytest.fixture(scope="session")
def reproduction(tmp_path_factory, small_dataset):
    """Every figure on the small data: (output folder, Reproduction)."""
    from wksviewer.paper.run import reproduce

    out = tmp_path_factory.mktemp("paper")
    return out, reproduce(out, [small_dataset], settings=SMALL)


def result_of(reproduction, number: int):
    _, made = reproduction
    found = [r for r in made.results if r.number == number]
    assert found, f"Fig. {number} was not made: {made.failures}"
    return found[0]


def lines_of(ax) -> list[np.ndarray]:
    """The y data of every line of a matplotlib axes."""
    return [np.asarray(line.get_ydata(), np.float64) for line in ax.get_lines()]
