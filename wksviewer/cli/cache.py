"""``wksviewer cache``: where the spectrum cache is, how big, its cap; clear it or apply a cap.

::

    wksviewer cache                    # place, size, number of spectra, cap
    wksviewer cache --clear            # remove every cached spectrum (other files stay)
    wksviewer cache --prune [--limit 1G]   # remove the least recently used down to the cap

The cap of the default folder is ``$WKSVIEWER_CACHE_LIMIT`` (e.g. ``2G``, ``500M``, ``none``;
default 2 GB): every command and the app apply it after writing a spectrum there.
"""

from __future__ import annotations

import sys

from ._common import CommandError

__all__ = ["register", "run"]


def register(sub) -> None:
    """Add the ``cache`` sub-command to ``sub`` (argparse sub-parsers)."""
    from ..core.cache import DEFAULT_LIMIT, LIMIT_ENV, format_size

    p = sub.add_parser(
        "cache", help="show, clear or cap the spectrum cache",
        description="Show where the spectrum cache is and how much it holds; clear it, or "
        "remove the least recently used spectra down to a cap. The default folder is capped "
        f"at ${LIMIT_ENV} (default {format_size(DEFAULT_LIMIT)}; 'none' for no cap) after "
        "every spectrum written to it; files the cache did not make are never removed.")
    action = p.add_mutually_exclusive_group()
    action.add_argument("--clear", action="store_true", help="remove every cached spectrum")
    action.add_argument("--prune", action="store_true",
                        help="remove the least recently used spectra down to the cap")
    p.add_argument("--limit", metavar="SIZE",
                   help=f"with --prune: the cap (e.g. 1G, 300M; default ${LIMIT_ENV})")
    p.set_defaults(run=run)


def run(args) -> int:
    from ..core.cache import (cache_dir, cache_usage, clear_cache, format_size, parse_size,
                              prune, size_limit)

    if args.limit is not None and not args.prune:
        raise CommandError("--limit goes with --prune (the standing cap is "
                           "$WKSVIEWER_CACHE_LIMIT)")
    folder = cache_dir()
    limit = size_limit()
    if args.limit is not None:
        try:
            limit = parse_size(args.limit)
        except ValueError as exc:
            raise CommandError(f"--limit: {exc}") from None
    before = cache_usage(folder)
    if args.clear or args.prune:
        removed = clear_cache(folder) if args.clear else prune(folder, limit)
        after = cache_usage(folder)
        print(f"removed {len(removed)} spectr{'um' if len(removed) == 1 else 'a'} "
              f"({format_size(before.n_bytes - after.n_bytes)})", file=sys.stderr)
        before = after
    print(before.describe(limit) if limit is not None else f"{before.describe()} (no cap)")
    return 0
