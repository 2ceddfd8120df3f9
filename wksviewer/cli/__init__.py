"""The ``wksviewer`` command.

``wksviewer`` alone opens the app on the bundled demo; ``wksviewer A.obj [B.ply]`` opens the
app on those files; sub-commands run the headless jobs (one module each: :mod:`.descriptors`,
:mod:`.batch`, :mod:`.eval`, :mod:`.perturb`, :mod:`.paper`, :mod:`.cache`; :mod:`.view` opens
the app). This module builds the parser from them; they import only :mod:`._common` and the
core (and :mod:`.paper` the figures' package), never this module.

Errors are one line, ``wksviewer: error: FILE: what is wrong``, with exit status 2;
Ctrl-C cancels a running job (exit status 130).
"""

from __future__ import annotations

import argparse
import difflib
import os
import sys

from . import batch, cache, descriptors, eval, paper, perturb
from ._common import CommandError
from .view import run_view

__all__ = ["main", "COMMANDS"]

#: The sub-command modules, in the order ``--help`` lists them; each has ``register(sub)``.
COMMANDS = (descriptors, batch, eval, perturb, paper, cache)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wksviewer",
        description="Explore the Wave Kernel Signature. Without a sub-command, opens the viewer "
        "(on the bundled demo, or on the one or two MESH files given).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in COMMANDS:
        command.register(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None):
    # a warning (e.g. the eigensolver's fallback to eigsh) as one line of ours, after any
    # progress bar, never Python's "file:line: Category: …" with the source line
    print(f"\nwksviewer: warning: {message}", file=sys.stderr)


def main(argv=None) -> int:
    import warnings

    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _main(argv)


def _main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = _parser()
    commands = set(parser._subparsers._group_actions[0].choices)  # noqa: SLF001
    try:
        if argv and (argv[0] in commands or argv[0].startswith("-")):
            args = parser.parse_args(argv)
            if args.command is None:
                parser.print_help()
                return 0
            return int(args.run(args) or 0)
        if argv and not os.path.exists(argv[0]) and not os.path.splitext(argv[0])[1]:
            # neither a file nor a file name: a mistyped command, not a mesh for the viewer
            close = difflib.get_close_matches(argv[0], sorted(commands), n=1)
            hint = f"did you mean '{close[0]}'? " if close else ""
            raise CommandError(f"{argv[0]}: no such command or file ({hint}commands: "
                               f"{', '.join(sorted(commands))}; see wksviewer --help)")
        if len(argv) > 2:
            raise CommandError(f"the viewer opens one or two meshes, not {len(argv)}")
        return run_view(argv)
    except KeyboardInterrupt:
        print("\nwksviewer: cancelled", file=sys.stderr)
        return 130
    except CommandError as exc:
        print(f"wksviewer: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # MeshError and the like: one line, never a traceback
        from ..core import Cancelled, MeshError

        if isinstance(exc, Cancelled):
            print("wksviewer: cancelled", file=sys.stderr)
            return 130
        if isinstance(exc, MeshError):
            print(f"wksviewer: error: {exc}", file=sys.stderr)
            return 2
        raise
