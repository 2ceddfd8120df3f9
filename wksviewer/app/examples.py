"""File → Examples: the demo pair, and the teaching shapes made in code (sphere, ellipsoid,
torus), and the demo with a perturbed copy."""

from __future__ import annotations

from qtpy.QtWidgets import QMenu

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
    """Open an example into the window: the demo files, or shapes made in code (A, and B for
    the pair; B is emptied for a single shape)."""
    from ..core import demo, shapes

    if key not in EXAMPLE_TITLES:
        raise ValueError(f"unknown example {key!r}; choose from {tuple(EXAMPLE_TITLES)}")
    if key == "demo":
        try:
            paths = demo.demo_files()
        except FileNotFoundError as exc:
            window.show_error(str(exc))
            return
        window.open_paths([str(p) for p in paths])
        return
    if key == "demo-holes":
        _open_perturbed_demo(window, "holes", 3)
        return
    meshes = {"sphere-ellipsoid": (shapes.sphere(), shapes.ellipsoid()),
              "sphere": (shapes.sphere(), None), "ellipsoid": (shapes.ellipsoid(), None),
              "torus": (shapes.torus(), None)}[key]
    # a file still being read would land on top of the example
    for job in list(getattr(window, "jobs", [])):
        if getattr(job, "stage", "") == "load":
            job.cancel()
    for slot, mesh in enumerate(meshes):
        window.session.set_mesh(slot, mesh, None)
        if mesh is not None:
            window.start_spectrum(slot)


def _open_perturbed_demo(window, kind: str, strength: int) -> None:
    """Demo pose A as A, and B made from it by the Perturb dock (background job, with its
    ground truth, so the true correspondent and the hit rate show)."""
    from ..core import demo
    from ..core.mesh import MeshError
    from ..core.meshio import load_mesh

    dock = window.dock("perturb")
    if dock is None:
        window.show_error("this example needs the Perturb dock, which is not loaded")
        return
    try:
        path = demo.demo_files()[0]
        mesh = load_mesh(path)
    except (FileNotFoundError, MeshError) as exc:
        window.show_error(str(exc))
        return
    for job in list(getattr(window, "jobs", [])):
        if getattr(job, "stage", "") == "load":
            job.cancel()
    window.session.set_mesh(0, mesh, str(path))
    window.session.set_mesh(1, None, None)
    window.start_spectrum(0)
    dock.kind_box.setCurrentIndex(dock.kind_box.findData(kind))
    dock.seed_box.setValue(0)
    dock.show()
    dock.raise_()
    dock.make(strength)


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
