"""Help → What the views show covers every dock; Help → About gives the version and the
paper's reference (issue 16, "Help")."""

from __future__ import annotations

import pytest

from wksviewer import __version__

pytestmark = pytest.mark.gui


def test_the_help_page_explains_every_dock_and_about_names_version_and_paper(make_window,
                                                                            qtbot):
    window = make_window()
    qtbot.waitUntil(lambda: window.docks_arranged, timeout=5000)
    assert "What the views show" in [a.text().replace("&", "")
                                     for a in window.menu("&Help").actions()]
    window.help_action.trigger()
    dialog = window.help_dialog
    qtbot.waitUntil(dialog.isVisible, timeout=3000)
    text = dialog.browser.toPlainText()
    for dock in window.docks:  # every dock of the window has its paragraph
        assert any(line.startswith(dock.windowTitle()) for line in text.splitlines()), \
            dock.windowTitle()
    assert "viewports" in text and "Reset to the paper's parameters" in text
    window.help_action.trigger()  # one page, raised again
    assert window.help_dialog is dialog
    dialog.close()

    window.about_action.trigger()
    box = window.about_dialog
    qtbot.waitUntil(box.isVisible, timeout=3000)
    about = box.text()
    assert f"wksviewer {__version__}" in about
    assert "The Wave Kernel Signature: a quantum mechanical approach to shape analysis" in about
    assert "Aubry" in about and "Cremers" in about and "2011" in about
    box.close()
