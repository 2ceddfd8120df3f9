"""Children that a test interrupts with Ctrl-C."""

from __future__ import annotations

import signal


def interruptible() -> None:
    """``preexec_fn`` for a child the test will Ctrl-C: SIGINT back to its default, as a
    terminal's foreground job has it. A test run started in the background of a shell (or by
    some CI runners) inherits SIGINT ignored, and Python keeps an inherited SIG_IGN, so the
    child would never see the Ctrl-C."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
