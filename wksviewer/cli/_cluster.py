"""Running a command's jobs on Dask distributed: the cluster options, the client, and the loop
over finished tasks with one progress bar (``batch`` and ``eval --pairs`` share them).

Dask is imported inside these functions only, so commands that do not use it never load it.
Without ``--scheduler`` a :class:`~distributed.LocalCluster` of worker processes is started
for the command and closed after it; with one, the command's tasks run on that cluster
(``dask scheduler`` and ``dask worker``, dask-jobqueue, Kubernetes) and the cluster is left
running. A worker that dies mid-task has its tasks run again elsewhere (Dask gives up on a
task that killed three workers: that mesh then fails alone).
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time

from ._common import CommandError, TextProgress, check_range

__all__ = ["add_cluster_arguments", "DaskCluster", "run_jobs", "check_cluster_arguments",
           "default_workers"]


def default_workers() -> int:
    """Worker processes of the local cluster by default: one per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def add_cluster_arguments(p) -> None:
    """``--scheduler``, ``--workers``, ``--threads-per-worker``."""
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on an existing Dask cluster (e.g. tcp://host:8786, from "
                   "`dask scheduler`); its workers must see the input, output and cache folders")
    p.add_argument("--workers", type=int, metavar="N",
                   help=f"worker processes of the local cluster (default one per core, here "
                   f"{default_workers()})")
    p.add_argument("--threads-per-worker", type=int, metavar="T",
                   help="threads of each local worker (default 1)")


def check_cluster_arguments(args) -> None:
    """CommandError for sizes out of range, or sizes given with ``--scheduler``."""
    for option, value in (("--workers", args.workers),
                          ("--threads-per-worker", args.threads_per_worker)):
        if value is not None:
            check_range(option, value, 1, 1024, what="an integer")
        if value is not None and args.scheduler:
            raise CommandError(f"{option} sizes the local cluster; the cluster at "
                               f"{args.scheduler} has its own workers")


class DaskCluster:
    """The command's Dask client, started on first use: on ``--scheduler``, or on a new local
    cluster that is closed with this object (also on Ctrl-C). A command with nothing left to
    compute never starts one. Prints the dashboard's address when there is one.

    Use as a context manager; :attr:`client` starts it.
    """

    def __init__(self, args, stream=None):
        self.args = args
        self.stream = stream or sys.stderr
        self._client = None
        self._cluster = None
        self._environment: dict = {}

    def __enter__(self) -> "DaskCluster":
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise CommandError("this command runs on Dask: pip install "
                               "'dask[distributed]'") from None
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def client(self):
        if self._client is None:
            self._client = self._start()
        return self._client

    def _start(self):
        import dask
        from distributed import Client, LocalCluster

        args = self.args
        if args.scheduler:
            try:
                client = Client(args.scheduler, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:
                message = " ".join(str(exc).split()) or type(exc).__name__
                raise CommandError(f"{args.scheduler}: cannot reach a Dask scheduler "
                                   f"({message})") from None
        else:
            workers = args.workers or default_workers()
            threads = args.threads_per_worker or 1
            # Ctrl-C reaches the whole foreground process group: the worker processes start
            # with SIGINT ignored (Python keeps an inherited SIG_IGN), so only this process
            # stops and it closes the cluster, instead of every worker printing a traceback
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN) \
                if threading.current_thread() is threading.main_thread() else None
            try:
                # a free port: never the fixed 8787 another user's cluster may hold
                # set before a worker starts (numpy reads it once, on import); a nanny keeps
                # it for the workers it restarts. A value in our environment (the user's)
                # wins, as in Dask; Dask also writes these into our os.environ as it spawns,
                # which _restore_environment undoes
                environ = {**dask.config.get("distributed.nanny.pre-spawn-environ", {}),
                           **_blas_environment(workers * threads)}
                self._environment = {k: os.environ.get(k) for k in environ}
                with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
                    self._cluster = LocalCluster(n_workers=workers, threads_per_worker=threads,
                                                 processes=True, dashboard_address=":0",
                                                 silence_logs=logging.ERROR)
                self._restore_environment()
            finally:
                if previous is not None:
                    signal.signal(signal.SIGINT, previous)
            client = Client(self._cluster)
            print(f"wksviewer: local Dask cluster: {workers} worker{'s' * (workers != 1)} × "
                  f"{threads} thread{'s' * (threads != 1)}", file=self.stream)
        # without bokeh (not part of dask[distributed]) a local "dashboard" serves no pages
        if ((self._cluster is None or _has_dashboard())
                and "dashboard" in client.scheduler_info().get("services", {})):
            print(f"wksviewer: Dask dashboard at {client.dashboard_link}", file=self.stream)
        return client

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None
            self._restore_environment()

    def _restore_environment(self) -> None:
        for name, value in self._environment.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _blas_environment(tasks_at_once: int) -> dict:
    """BLAS threads of each local worker: the cores shared out among the tasks that run at
    once (Dask's own default is 1, which leaves a core idle under one single-threaded worker;
    the eigensolver's large products use two)."""
    count = str(max(1, default_workers() // tasks_at_once))
    return {name: count for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                     "MKL_NUM_THREADS")}


def _has_dashboard() -> bool:
    # the dashboard needs bokeh, which dask[distributed] does not install
    import importlib.util

    return importlib.util.find_spec("bokeh") is not None


def run_jobs(cluster: DaskCluster, function, calls, bar: TextProgress, label: str,
             start: float = 0.0, stop: float = 1.0):
    """Run ``function(*call)`` for every call as tasks; yield ``(index, result)`` as each
    finishes, ``result`` being the exception for a task Dask could not run (a worker that
    died three times under it).

    ``bar`` moves from ``start`` to ``stop`` with ``label done/total`` and an ETA. On any
    exit (Ctrl-C included) the tasks still pending are cancelled.
    """
    from distributed import as_completed

    calls = list(calls)
    if not calls:
        return
    client = cluster.client
    futures = [client.submit(function, *call, pure=False) for call in calls]
    index = {future.key: i for i, future in enumerate(futures)}
    began = time.perf_counter()
    done = 0
    bar(start, f"{label} 0/{len(calls)}")
    try:
        for future in as_completed(futures):
            try:
                result = future.result()
            except Exception as exc:  # noqa: BLE001 - KilledWorker and the like: one row
                result = exc
            done += 1
            elapsed = time.perf_counter() - began
            eta = elapsed / done * (len(calls) - done)
            bar(start + (stop - start) * done / len(calls),
                f"{label} {done}/{len(calls)}" + (f", ETA {_duration(eta)}"
                                                  if done < len(calls) else ""))
            yield index[future.key], result
            future.release()
    finally:
        client.cancel([f for f in futures if not f.done()])


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 60}m{seconds % 60:02d}s" if seconds >= 60 else f"{seconds}s"
