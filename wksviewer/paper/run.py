"""All the figures on every data set, then the report: what ``wksviewer paper`` and the app's
Help → Reproduce the paper's figures run.

A figure that cannot be made on a data set (a mesh it cannot read, a shape its rule cannot
use) is reported in its place on the page and in :attr:`Reproduction.failures`; the others are
still made. Cancel stops the run (:class:`~wksviewer.core.progress.Cancelled`); what was
written by then stays, the page is not.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

from ..core.mesh import MeshError
from ..core.progress import CancelFn, ProgressFn, sub_progress
from .data import DataError, DataSet
from .figures import FIGURES, FigureResult
from .report import write_report
from .workbench import Settings, Workbench

__all__ = ["Reproduction", "reproduce", "reproduce_child"]

# Rough shares of a run's time by figure (Fig. 8 evaluates 45 pairs), for the progress bar.
_WEIGHTS = {1: 1, 2: 1, 3: 4, 4: 1, 5: 2, 6: 2, 7: 1, 8: 12}


@dataclass
class Reproduction:
    """What a run made.

    Attributes
    ----------
    index : Path or None
        The page (None before it is written).
    results : list of FigureResult
    failures : list of (figure, data set key, message)
    seconds : dict
        ``"total"`` and ``"<data set key> fig <n>"``: wall-clock seconds.
    """

    index: Optional[Path] = None
    results: list = field(default_factory=list)
    failures: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)

    def timing(self) -> str:
        """One line: the whole run and each data set."""
        sets: dict[str, float] = {}
        for key, value in self.seconds.items():
            if key != "total":
                sets[key.split(" ")[0]] = sets.get(key.split(" ")[0], 0.0) + value
        parts = ", ".join(f"{key} {value:.0f} s" for key, value in sets.items())
        return f"The run took {self.seconds.get('total', 0.0):.0f} s ({parts})."


def reproduce(out, datasets: Sequence[DataSet], figures: Sequence[int] = tuple(FIGURES),
              settings: Settings = Settings(), cache=True,
              progress: Optional[ProgressFn] = None,
              cancel: Optional[CancelFn] = None) -> Reproduction:
    """Make ``figures`` on every data set into the existing folder ``out`` and write the report.

    Parameters
    ----------
    out : path
        The folder the images, ``index.html`` and ``numbers.json`` go to (it must exist).
    datasets : sequence of DataSet
    figures : sequence of int
        Figure numbers, 1–8.
    settings : Settings
    cache : bool or path
        The spectrum cache.
    progress, cancel : the :mod:`~wksviewer.core.progress` protocol
    """
    out = Path(out)
    bench = Workbench(settings, cache, cancel)
    made = Reproduction()
    jobs = [(dataset, number) for dataset in datasets for number in figures]
    total = sum(_WEIGHTS[number] for _, number in jobs) or 1
    start = time.perf_counter()
    done = 0.0
    for dataset, number in jobs:
        share = _WEIGHTS[number] / total
        report = sub_progress(progress, done, done + share)
        bench.progress = lambda fraction, message, report=report, dataset=dataset: report(
            fraction, f"{dataset.key}: {message}")
        bench.status(0.0, f"Fig. {number}")
        began = time.perf_counter()
        try:
            result: FigureResult = FIGURES[number](bench, dataset, out)
        except (DataError, MeshError, ValueError) as exc:
            made.failures.append((number, dataset.key, " ".join(str(exc).split())))
        else:
            made.results.append(result)
        made.seconds[f"{dataset.key} fig {number}"] = time.perf_counter() - began
        done += share
    made.seconds["total"] = time.perf_counter() - start
    if progress:
        progress(1.0, "writing the report")
    made.index = write_report(out, made.results, settings, datasets, made.failures,
                              made.timing())
    return made


def reproduce_child(channel, stop, out, data: Optional[str], figures: Sequence[int],
                    settings: Settings) -> None:
    """:func:`reproduce` in a child process of the app (see
    :class:`~wksviewer.app.workers.ProcessJob`): the demo and, with ``data``, that folder;
    progress, then the :class:`Reproduction` (its figures' matplotlib objects dropped) or the
    reason it was not made, go to ``channel``; ``stop`` (an event) cancels."""
    from ..core.progress import Cancelled
    from .data import demo_dataset, folder_dataset

    last = [0.0]

    def progress(fraction: float, message: str = "") -> None:
        now = time.monotonic()
        if now - last[0] >= 0.1 or fraction >= 1.0:  # a few messages a second are plenty
            last[0] = now
            channel.put(("progress", float(fraction), str(message)))

    try:
        datasets = [demo_dataset()] + ([folder_dataset(data)] if data else [])
        made = reproduce(out, datasets, figures, settings, progress=progress,
                         cancel=stop.is_set)
    except Cancelled:
        channel.put(("cancelled",))
    except (DataError, MeshError, ValueError, OSError) as exc:
        channel.put(("error", " ".join(str(exc).split())))
    except Exception as exc:  # noqa: BLE001 - the parent shows it in plain words
        channel.put(("error", f"unexpected {type(exc).__name__}: {exc}"))
    else:
        made.results = [dataclasses.replace(r, figure=None) for r in made.results]
        channel.put(("done", made))
