"""The threads the fast solver uses: BLAS thread limits for its many small dense operations,
the helper thread that runs half of a block solve, and waiting for work that holds no GIL
while a cancel is polled."""

from __future__ import annotations

import concurrent.futures
import contextlib
import threading
from typing import Optional

from threadpoolctl import ThreadpoolController

from ..progress import CancelFn, check_cancel

_controller = None


def _blas():
    global _controller
    if _controller is None:
        _controller = ThreadpoolController()
    return _controller


def blas_threads() -> int:
    """The BLAS thread count now (a caller may have limited it with threadpoolctl): the solver
    runs its own two-thread steps only where this is at least 2."""
    counts = [pool["num_threads"] for pool in _blas().info() if pool["user_api"] == "blas"]
    return min(counts) if counts else 1


_serial_lock = threading.Lock()
_serial_depth = 0
_serial_limit = None


@contextlib.contextmanager
def serial_blas():
    """A context with one BLAS thread, for the many small dense operations.

    Measured here (2 cores shared with other jobs): a 16-column SVQB took 0.4 s with two
    OpenBLAS threads and 2 ms with one, and the whole solve went from 66 s to 3 s, because
    threads that wait for each other on tiny products lose their time slices. Large
    products (the basis against a block) keep the default thread count.

    BLAS's thread count belongs to the process, so the contexts of all threads share one
    limit: the first to enter sets it, the last to leave restores the count from before.
    (threadpoolctl's own contexts each restore what they found, so two threads whose
    contexts overlap left BLAS at one thread for the rest of the process.)
    """
    global _serial_depth, _serial_limit
    with _serial_lock:
        if _serial_depth == 0:
            _serial_limit = _blas().limit(limits=1, user_api="blas")
        _serial_depth += 1
    try:
        yield
    finally:
        with _serial_lock:
            _serial_depth -= 1
            if _serial_depth == 0:
                _serial_limit.restore_original_limits()
                _serial_limit = None


_helper = None


def in_parallel(first, second):
    """Run ``first()`` in a helper thread and ``second()`` here (both release the GIL)."""
    global _helper
    if _helper is None:
        _helper = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="wksviewer-solve")
    future = _helper.submit(first)
    try:
        second()
    finally:
        error = future.exception()
    if error is not None:
        raise error


def cancellable(work, cancel: Optional[CancelFn], poll: float = 0.05):
    """Run ``work()`` (a sparse factorization, which releases the GIL) in a thread and poll
    ``cancel`` meanwhile, so that a cancel is honoured within ``poll`` seconds. A cancelled
    factorization finishes in the background and is thrown away."""
    if cancel is None:
        return work()
    outcome = {}

    def run():
        try:
            outcome["value"] = work()
        except BaseException as exc:  # handed to the caller below
            outcome["error"] = exc

    thread = threading.Thread(target=run, name="wksviewer-factorization", daemon=True)
    thread.start()
    while thread.is_alive():
        thread.join(poll)
        check_cancel(cancel)
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]
