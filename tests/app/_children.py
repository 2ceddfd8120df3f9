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
