"""The docks of DOCKS are added by the window, listed in View and hideable."""

from __future__ import annotations

import pytest

pytest.importorskip("pytestqt")

from ..conftest import dock  # noqa: E402

pytestmark = pytest.mark.gui


def test_teaching_docks_are_listed_and_hideable(window):
    names = {d.objectName() for d in window.docks}
    assert {"teaching-signature", "teaching-spectrum", "teaching-fields"} <= names
    view_actions = {a.text() for a in window.view_menu.actions()}
    for name in ("teaching-signature", "teaching-spectrum", "teaching-fields"):
        d = dock(window, name)
        assert d.windowTitle() in view_actions
        d.toggleViewAction().trigger()
        assert not d.isVisible()
        d.toggleViewAction().trigger()
        assert d.isVisible()
