"""The session's events: a list of callbacks, called in order (the napari way: the model knows
nothing of its views, the views subscribe)."""

from __future__ import annotations

import logging
from typing import Callable

__all__ = ["Event"]

log = logging.getLogger(__name__)


class Event:
    """A list of callbacks. ``connect(fn)``, ``disconnect(fn)``, ``emit(*args)``.

    A callback that raises is logged and does not stop the others: one broken panel must not
    take the session down.
    """

    def __init__(self, name: str):
        self.name = name
        self._callbacks: list[Callable] = []

    def connect(self, callback: Callable) -> Callable:
        if callback not in self._callbacks:
            self._callbacks.append(callback)
        return callback

    def disconnect(self, callback: Callable) -> None:
        if callback in self._callbacks:
            self._callbacks.remove(callback)

    def emit(self, *args) -> None:
        for callback in list(self._callbacks):
            try:
                callback(*args)
            except Exception:  # noqa: BLE001 - see the class docstring
                log.exception("a subscriber of %s failed", self.name)

    def __len__(self) -> int:
        return len(self._callbacks)
