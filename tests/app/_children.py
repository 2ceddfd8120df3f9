"""Targets for :class:`wksviewer.app.workers.ProcessJob` children in the tests (a spawned
child imports its target by name, so they live in a module of their own)."""

import os
import time


def die(channel, stop, code):
    """Ends at once, without a word."""
    channel.put(("progress", 0.5, "halfway"))
    time.sleep(0.2)
    os._exit(code)


def deaf(channel, stop):
    """Works on and never looks at ``stop``: only terminating it ends it."""
    channel.put(("progress", 0.1, "busy"))
    while True:
        time.sleep(0.05)


def deaf_writer(channel, stop, folder):
    """Writes a file atomically and never finishes it, nor looks at ``stop``."""
    from pathlib import Path

    from wksviewer.core.files import atomic_write

    with atomic_write(Path(folder) / "figure.png") as out:
        out.write(b"half a picture")
        channel.put(("progress", 0.1, "writing"))
        while True:
            time.sleep(0.05)
