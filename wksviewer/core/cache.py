"""The on-disk spectrum cache: where it lives, the key of a spectrum, reading and writing a file.

A spectrum is stored under a key that hashes everything it depends on (the mesh's content hash,
k, the Laplacian and solver asked for, the normalization). Files are ``.npz`` without pickles;
a corrupt or foreign one is ignored and recomputed.

Size. The eigenvectors are stored as float32 (half the bytes; read back as float64): measured
on the unit-area sphere and the demo pair, the WKS and the picks they feed agree with float64
φ to well under the tolerances the app works at (see ``benchmarks/bench_cache_precision.py``
and ``tests/core/test_cache.py``); eigenvalues and masses stay float64. The default folder
(``compute_spectrum(cache=True)``) is capped: after each write the least recently used
spectra (a read refreshes a file's time) are removed until the folder holds at most
:func:`size_limit` bytes (``$WKSVIEWER_CACHE_LIMIT``, e.g. ``2G``, ``500M``, ``none``; the
app sets it from its settings). A folder given explicitly (``batch --cache DIR``) is the
user's and is not capped. Only the cache's own files (``<32 hex digits>.npz``, the names
:func:`cache_key` makes) are ever removed by :func:`prune` and :func:`clear_cache`; anything
else in the folder is left alone and counted as foreign.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import time
import warnings
from pathlib import Path
from dataclasses import dataclass, field
from typing import Iterable, Optional

import numpy as np

from .files import TEMPORARY_PREFIX, atomic_write

__all__ = ["cache_dir", "cache_key", "read_spectrum", "write_spectrum", "remove_stale_temporaries",
           "CacheWarning", "CACHE_FORMAT", "STALE_AFTER", "CacheUsage", "cache_usage",
           "cache_files", "is_cache_file", "clear_cache", "prune", "size_limit", "parse_size",
           "format_size", "prune_after_run", "over_cap", "LIMIT_ENV", "DEFAULT_LIMIT", "EVECS_DTYPE"]

#: Bump when the meaning of a cached file changes (3: float32 eigenvectors).
CACHE_FORMAT = 3
#: How the eigenvectors are stored on disk (read back as float64).
EVECS_DTYPE = np.float32
#: The environment variable that caps the default cache folder (bytes, or "none").
LIMIT_ENV = "WKSVIEWER_CACHE_LIMIT"
#: The cap when ``$WKSVIEWER_CACHE_LIMIT`` is not set: 2 GiB (about 16 spectra of 50k vertices
#: and 300 eigenpairs, at 60 MB each).
DEFAULT_LIMIT = 2 * 1024 ** 3
#: A file of the cache: the name cache_key makes.
_OWN_NAME = re.compile(r"[0-9a-f]{32}\.npz")
#: What atomic_write names its temporary file while it writes one of those.
_OWN_TEMPORARY = re.compile(re.escape(TEMPORARY_PREFIX) + r"[0-9a-f]{32}\.npz\..+")
_UNITS = {"": 1, "b": 1, "k": 1024, "kb": 1024, "kib": 1024, "m": 1024 ** 2, "mb": 1024 ** 2,
          "mib": 1024 ** 2, "g": 1024 ** 3, "gb": 1024 ** 3, "gib": 1024 ** 3,
          "t": 1024 ** 4, "tb": 1024 ** 4, "tib": 1024 ** 4}
#: A temporary file in the cache older than this (seconds) is the remains of a killed write.
STALE_AFTER = 3600.0

_swept: set = set()


class CacheWarning(UserWarning):
    """The cache could not be used as it is (a file was unusable, or could not be written);
    the spectrum is computed anyway."""


def cache_dir() -> Path:
    """Where spectra are cached: ``$WKSVIEWER_CACHE_DIR`` (relative to the current folder if it
    is relative) or the user cache directory (``$XDG_CACHE_HOME/wksviewer/spectra``, by
    default ``~/.cache/wksviewer/spectra``). A relative ``$XDG_CACHE_HOME`` is ignored, as the
    XDG rules say, with a :class:`CacheWarning` that says so."""
    env = os.environ.get("WKSVIEWER_CACHE_DIR")
    if env:
        return Path(env).absolute()
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg and not os.path.isabs(xdg):
        warnings.warn(CacheWarning(
            f"XDG_CACHE_HOME={xdg} is not an absolute path, so it is ignored (the XDG rule); "
            "spectra are cached under ~/.cache"), stacklevel=2)
    import platformdirs

    return Path(platformdirs.user_cache_dir("wksviewer")) / "spectra"


def remove_stale_temporaries(folder: Path, older_than: float = STALE_AFTER) -> list[Path]:
    """Delete the temporary files a killed write of a spectrum left in ``folder``
    (``.tmp-<key>.npz.*`` older than ``older_than`` seconds; a younger one may belong to a
    write still running; another program's ``.tmp-*`` files are left alone). Once per folder
    and process. Returns the paths removed."""
    folder = Path(folder)
    if folder in _swept:
        return []
    _swept.add(folder)
    removed = []
    now = time.time()
    try:
        candidates = list(folder.glob(TEMPORARY_PREFIX + "*"))
    except OSError:
        return removed
    for path in candidates:
        if not _OWN_TEMPORARY.fullmatch(path.name):
            continue
        try:
            if path.is_file() and now - path.stat().st_mtime > older_than:
                path.unlink()
                removed.append(path)
        except OSError:
            continue
    return removed


def cache_key(mesh_hash: str, k: int, laplacian: str, solver: str,
              zero_tolerance: float) -> str:
    """The file name (without ``.npz``) of a spectrum: a hash of everything it depends on."""
    fields = {"format": CACHE_FORMAT, "mesh": mesh_hash, "k": int(k), "laplacian": laplacian,
              "solver": solver, "normalization": "unit-area", "zero_tolerance": zero_tolerance}
    text = json.dumps(fields, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def read_spectrum(path: Path, key: str, mesh_hash: str, n_vertices: int) -> Optional[dict]:
    """The fields of a cached :class:`~wksviewer.core.spectrum.Spectrum` (all but
    ``mesh_hash``) and ``next_eval``, the eigenvalue after the last one kept (None where the
    file does not say), or None when the file is absent or unusable (a :class:`CacheWarning`
    says so; it is recomputed, never trusted)."""
    if not path.exists():
        return None
    try:
        archive = np.load(path, allow_pickle=False)
    except Exception:  # noqa: BLE001 - numpy raises many kinds for a file that is no archive
        _unusable(path, "not an .npz archive")
        return None
    try:
        with archive as data:
            if str(data["key"]) != key or str(data["mesh_hash"]) != mesh_hash:
                raise ValueError("key mismatch")
            evals = np.array(data["evals"], np.float64)
            evecs = np.array(data["evecs"], np.float64)
            mass = np.array(data["mass"], np.float64)
            meta = json.loads(str(data["meta"]))
        n = n_vertices
        if evecs.ndim != 2 or evecs.shape != (n, evals.shape[0]) or mass.shape != (n,):
            raise ValueError("shapes do not fit the mesh")
        if not (np.isfinite(evals).all() and np.isfinite(evecs).all() and np.isfinite(mass).all()):
            raise ValueError("non-finite values")
        if evals.shape[0] == 0 or (np.diff(evals) < 0).any() or evals[0] <= 0:
            raise ValueError("eigenvalues not positive ascending")
        fields = dict(evals=evals, evecs=evecs, mass=mass,
                      n_components=int(meta["n_components"]), laplacian=str(meta["laplacian"]),
                      laplacian_reason=str(meta["laplacian_reason"]),
                      solver=str(meta["solver"]), area=float(meta["area"]),
                      next_eval=_optional_float(meta.get("next_eval")))
    except Exception as exc:  # noqa: BLE001 - a corrupt or foreign file is never trusted
        _unusable(path, str(exc).strip().splitlines()[0] if str(exc).strip()
                  else type(exc).__name__)
        return None
    _touch(path)
    return fields


def _optional_float(value) -> Optional[float]:
    if value is None:
        return None
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError("the eigenvalue after the last is not a positive number")
    return value


def _touch(path: Path) -> None:
    """Mark a file as just used (its modification time; access times are often not kept)."""
    try:
        os.utime(path)
    except OSError:
        pass  # a read-only cache still serves; it just cannot order its files


def _unusable(path: Path, reason: str) -> None:
    warnings.warn(CacheWarning(f"ignoring unusable spectrum cache {path} ({reason}); computing "
                               "the spectrum again"), stacklevel=4)


def write_spectrum(path: Path, key: str, spectrum, next_eval: Optional[float] = None) -> None:
    """Write a spectrum to ``path`` atomically (a temporary file beside it, then a rename),
    its eigenvectors as :data:`EVECS_DTYPE`, with ``next_eval`` (the eigenvalue after its
    last, if known); a folder that cannot be written gives a :class:`CacheWarning`, not an
    error."""
    meta = json.dumps({"n_components": spectrum.n_components, "laplacian": spectrum.laplacian,
                       "laplacian_reason": spectrum.laplacian_reason, "solver": spectrum.solver,
                       "area": spectrum.area,
                       "next_eval": None if next_eval is None else float(next_eval)})
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(path, "wb") as out:
            np.savez(out, key=np.str_(key), mesh_hash=np.str_(spectrum.mesh_hash),
                     evals=spectrum.evals, evecs=np.asarray(spectrum.evecs, EVECS_DTYPE),
                     mass=spectrum.mass,
                     meta=np.str_(meta))
    except OSError as exc:  # a read-only or full cache folder must not break the computation
        warnings.warn(CacheWarning(f"could not write spectrum cache {path} "
                                   f"({exc.strerror or exc})"), stacklevel=3)


# ---------------------------------------------------------------------- managing the folder


@dataclass(frozen=True)
class CacheUsage:
    """What a cache folder holds.

    Attributes
    ----------
    folder : Path
    n_files : int
        Spectra (the cache's own files).
    n_bytes : int
        Their total size.
    foreign : list of Path
        Other entries of the folder (never removed by the cache).
    """

    folder: Path
    n_files: int
    n_bytes: int
    foreign: list = field(default_factory=list)

    def describe(self, limit: Optional[int] = None) -> str:
        """One line for the user."""
        text = (f"{self.n_files} spectr{'um' if self.n_files == 1 else 'a'}, "
                f"{format_size(self.n_bytes)} in {self.folder}")
        if limit is not None:
            text += f" (cap {format_size(limit)})"
        if self.foreign:
            text += f"; {len(self.foreign)} other file{'s' if len(self.foreign) != 1 else ''} left alone"
        return text


def is_cache_file(path) -> bool:
    """Whether ``path`` is named as the cache names its spectra (a regular file, not a link)."""
    path = Path(path)
    return bool(_OWN_NAME.fullmatch(path.name)) and path.is_file() and not path.is_symlink()


def cache_files(folder=None) -> list[tuple[Path, int, float]]:
    """The spectra in ``folder`` (default :func:`cache_dir`): (path, bytes, last use as a
    modification time), least recently used first. A missing folder holds none."""
    folder = cache_dir() if folder is None else Path(folder)
    rows = []
    try:
        entries = list(folder.iterdir())
    except OSError:
        return rows
    for path in entries:
        if not is_cache_file(path):
            continue
        try:
            info = path.stat()
        except OSError:
            continue  # removed meanwhile (another process pruned it)
        rows.append((path, int(info.st_size), float(info.st_mtime)))
    rows.sort(key=lambda row: (row[2], row[0].name))
    return rows


def cache_usage(folder=None) -> CacheUsage:
    """How many spectra ``folder`` (default :func:`cache_dir`) holds, their size, and what
    else is in it."""
    folder = cache_dir() if folder is None else Path(folder)
    rows = cache_files(folder)
    own = {row[0].name for row in rows}
    try:
        foreign = sorted(p for p in folder.iterdir() if p.name not in own)
    except OSError:
        foreign = []
    return CacheUsage(folder, len(rows), sum(row[1] for row in rows), foreign)


def _remove(rows) -> list[Path]:
    removed = []
    for path, _size, _used in rows:
        try:
            path.unlink()
            removed.append(path)
        except FileNotFoundError:
            continue
        except OSError as exc:
            warnings.warn(CacheWarning(f"could not remove {path} from the spectrum cache "
                                       f"({exc.strerror or exc})"), stacklevel=3)
    return removed


def clear_cache(folder=None) -> list[Path]:
    """Remove every spectrum from ``folder`` (default :func:`cache_dir`); other files stay.
    Returns the paths removed."""
    return _remove(cache_files(folder))


def prune(folder=None, limit: Optional[int] = None, keep: Iterable = ()) -> list[Path]:
    """Remove the least recently used spectra of ``folder`` until the rest take at most
    ``limit`` bytes (None: no cap); the files in ``keep`` (the one just written) stay.
    Returns the paths removed."""
    return _remove(over_cap(folder, limit, keep))


def over_cap(folder=None, limit: Optional[int] = None, keep: Iterable = ()) -> list:
    """The spectra :func:`prune` would remove for ``limit``: (path, bytes, last use) rows,
    least recently used first (a caller asks the user before a cap that empties the cache)."""
    if limit is None:
        return []
    rows = cache_files(folder)
    kept = {Path(p).name for p in keep}
    total = sum(row[1] for row in rows)
    victims = []
    for row in rows:
        if total <= limit:
            break
        if row[0].name in kept:
            continue
        victims.append(row)
        total -= row[1]
    return victims


def prune_after_run(folder) -> list[Path]:
    """Apply the user's cap (:func:`size_limit`) to ``folder``, the default cache that a run over
    many meshes (``batch``, ``eval --pairs``) handed its workers explicitly, once the run is
    over: during it a later phase may need every spectrum of the set, even a set larger than
    the cap. Returns the paths removed (the least recently used first)."""
    return prune(folder, size_limit())


def parse_size(text) -> Optional[int]:
    """Bytes from ``"2G"``, ``"500 MB"``, ``"1.5GiB"``, ``"123456"`` (powers of 1024);
    ``"none"``, ``"off"`` or ``"unlimited"`` → None (no cap).

    Raises
    ------
    ValueError
        Text that is no size, or a negative one; the message says what is expected.
    """
    value = str(text).strip().lower().replace(" ", "")
    if value in ("none", "off", "unlimited", "no"):
        return None
    match = re.fullmatch(r"(\d+(?:\.\d*)?|\.\d+)([a-z]*)", value)
    if not match or match.group(2) not in _UNITS:
        raise ValueError(f"{text!r} is not a size: give e.g. 2G, 500M, 1.5GiB, a number of "
                         "bytes, or none")
    return int(float(match.group(1)) * _UNITS[match.group(2)])


def format_size(n_bytes: int) -> str:
    """``1.5 GB``-style text (powers of 1024, as :func:`parse_size` reads them)."""
    value = float(n_bytes)
    for unit in ("bytes", "KB", "MB", "GB"):
        if value < 1024 or unit == "GB":
            break
        value /= 1024
    return f"{int(value)} bytes" if unit == "bytes" else f"{value:.3g} {unit}"


def size_limit() -> Optional[int]:
    """The cap of the default cache folder: ``$WKSVIEWER_CACHE_LIMIT``, else
    :data:`DEFAULT_LIMIT`; None for no cap. A value that is no size is ignored with a
    :class:`CacheWarning` (the default applies)."""
    text = os.environ.get(LIMIT_ENV)
    if text is None or not text.strip():
        return DEFAULT_LIMIT
    try:
        return parse_size(text)
    except ValueError as exc:
        warnings.warn(CacheWarning(f"{LIMIT_ENV}: {exc}; using the default cap "
                                   f"{format_size(DEFAULT_LIMIT)}"), stacklevel=2)
        return DEFAULT_LIMIT
