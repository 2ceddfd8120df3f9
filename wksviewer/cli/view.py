"""``wksviewer [A [B]]``: open the viewer (on the bundled demo, or on one or two mesh files)."""

from __future__ import annotations

from ._common import CommandError

__all__ = ["run_view"]


def run_view(meshes) -> int:
    """Start the app on ``meshes`` (a list of zero to two paths); its exit status."""
    try:
        from ..app.main import run_app
    except ImportError as exc:
        raise CommandError(f"the viewer cannot start: {exc}") from None
    return run_app(meshes)
