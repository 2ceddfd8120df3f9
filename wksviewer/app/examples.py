"""File → Examples: the demo pair, the teaching shapes made in code (sphere, ellipsoid, torus),
and the demo beside a perturbed copy of itself. Each goes into the slots through the window's
one ``put_mesh``, like a file."""

from __future__ import annotations

from qtpy.QtWidgets import QMenu

from .sources import FileSource, PerturbationSource, ShapeSource

__all__ = ["EXAMPLE_TITLES", "open_example", "install_examples_menu"]

#: Menu entries of File → Examples, in order: key → title.
EXAMPLE_TITLES = {
    "demo": "Critter in two poses (the demo pair)",
    "sphere-ellipsoid": "Sphere and ellipsoid (repeated eigenvalues split)",
    "sphere": "Sphere (repeated eigenvalues)",
    "ellipsoid": "Ellipsoid",
    "torus": "Torus",
    "demo-holes": "Critter and a copy with holes (strength 3, with ground truth)",
}


def open_example(window, key: str) -> None:
    """Open an example into ``window``: the demo files, shapes made in code (A, and B for the
    pair; B is emptied for a single shape), or demo pose A with a copy of it with holes as B
    (made in the background, with its ground truth, so the true correspondent and the hit rate
    show)."""
    from ..core import demo, shapes
    from ..core.mesh import MeshError
    from ..core.meshio import load_mesh

    if key not in EXAMPLE_TITLES:
        raise ValueError(f"unknown example {key!r}; choose from {tuple(EXAMPLE_TITLES)}")
    if key in ("demo", "demo-holes"):
        try:
            paths = demo.demo_files()
        except FileNotFoundError as exc:
            window.show_error(str(exc))
            return
        if key == "demo":
            for slot, path in enumerate(paths):
                window.put_mesh(slot, FileSource(str(path)))
            return
        try:
            original = load_mesh(paths[0])  # small: read here, so the copy can be made of it
        except MeshError as exc:
            window.show_error(str(exc))
            return
        window.put_mesh(0, ShapeSource(original))
        window.put_mesh(1, PerturbationSource(original, "holes", 3, 0))
        return
    meshes = {"sphere-ellipsoid": (shapes.sphere(), shapes.ellipsoid()),
              "sphere": (shapes.sphere(), None), "ellipsoid": (shapes.ellipsoid(), None),
              "torus": (shapes.torus(), None)}[key]
    for slot, mesh in enumerate(meshes):
        window.put_mesh(slot, None if mesh is None else ShapeSource(mesh))


def install_examples_menu(window) -> QMenu:
    """Add File → Examples to ``window`` (before Open Recent) and return that menu."""
    file_menu = window.menu("&File")
    menu = QMenu("&Examples", file_menu)
    for key, title in EXAMPLE_TITLES.items():
        action = menu.addAction(title)
        action.setObjectName(f"example-{key}")
        action.triggered.connect(lambda _=False, key=key: open_example(window, key))
    recent = getattr(window, "recent_menu", None)
    if recent is not None:
        file_menu.insertMenu(recent.menuAction(), menu)
    else:
        file_menu.addMenu(menu)
    return menu
