"""Soon: one call for many asks, none after a cancel, and before the window paints (what puts
a frame, the plots and the docks' texts of one action in one composition of the window)."""

from __future__ import annotations

import pytest

pytest.importorskip("pytestqt")

from qtpy.QtCore import QEvent, QObject  # noqa: E402
from qtpy.QtWidgets import QLabel  # noqa: E402

from wksviewer.app.soon import Soon  # noqa: E402

pytestmark = pytest.mark.gui


def test_many_asks_make_one_call_and_a_cancel_none(qtbot):
    calls = []
    soon = Soon(lambda: calls.append(1))
    for _ in range(3):
        soon.ask()
    assert soon.pending and calls == []  # later, not now
    qtbot.waitUntil(lambda: calls == [1])
    qtbot.wait(20)
    assert calls == [1] and not soon.pending
    soon.ask()
    soon.cancel()
    qtbot.wait(20)
    assert calls == [1]
    soon.ask()  # asked again after a cancel, while the first event may still be on its way
    qtbot.waitUntil(lambda: calls == [1, 1])
    qtbot.wait(20)
    assert calls == [1, 1]


def test_the_call_comes_before_the_paint(qtbot):
    label = QLabel("before")
    qtbot.addWidget(label)
    label.show()
    qtbot.waitExposed(label)
    qtbot.wait(50)
    order = []

    class Paints(QObject):
        def eventFilter(self, watched, event):  # noqa: N802 - Qt's name
            if watched is label and event.type() == QEvent.Paint:
                order.append(("paint", label.text()))
            return False

    paints = Paints()
    label.installEventFilter(paints)
    label.setText("asked")  # the window will paint this …
    soon = Soon(lambda: (order.append(("soon", None)), label.setText("done")))
    soon.ask()  # … after this call, which changes it once more
    qtbot.waitUntil(lambda: any(k == "paint" for k, _ in order))
    assert order[0] == ("soon", None), order
    assert ("paint", "asked") not in order  # the first paint shows the call's text
