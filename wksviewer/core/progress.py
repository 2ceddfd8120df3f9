"""Progress and cancellation for long computations, shared by the CLI and the app.

A long function takes ``progress(fraction, message)`` and ``cancel() -> bool`` callables.
It calls ``progress`` now and then with a fraction in [0, 1] and checks ``cancel`` often
enough to stop within a second, raising :class:`Cancelled`.
"""

from __future__ import annotations

import re
from typing import Callable, Optional

__all__ = ["Cancelled", "ProgressFn", "CancelFn", "check_cancel", "sub_progress", "no_progress",
           "step_of"]

ProgressFn = Callable[[float, str], None]
CancelFn = Callable[[], bool]


class Cancelled(Exception):
    """The user asked a running computation to stop."""


def step_of(message: str) -> str:
    """A progress message without its numbers: the step it names (its counts change while it
    runs). Those who show progress thin a step's messages, never a new step."""
    return re.sub(r"\d+", "#", message)


def no_progress(fraction: float, message: str = "") -> None:
    """A progress callback that ignores everything."""


def check_cancel(cancel: Optional[CancelFn]) -> None:
    """Raise :class:`Cancelled` if ``cancel`` says so."""
    if cancel is not None and cancel():
        raise Cancelled("cancelled")


def sub_progress(progress: Optional[ProgressFn], start: float, stop: float) -> ProgressFn:
    """Map a sub-task's [0, 1] progress onto [start, stop] of ``progress``."""
    if progress is None:
        return no_progress

    def report(fraction: float, message: str = "") -> None:
        fraction = min(max(float(fraction), 0.0), 1.0)
        progress(start + (stop - start) * fraction, message)

    return report
