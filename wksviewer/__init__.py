"""wksviewer: see and touch the Wave Kernel Signature (Aubry, Schlickewei & Cremers 2011)."""

import os

# OpenBLAS's idle threads spin for 2^28 cycles (about 0.1 s) after every call before they
# sleep. The fast eigensolver's block solves run on both cores between BLAS calls and lost
# one of them to the spinning thread: 25 ms per block of 16 solves against 40 ms (50k vertices).
# OpenBLAS reads this when it loads, so it takes effect where wksviewer is imported before
# numpy (the app, the command line, the benchmarks); elsewhere only the speed differs.
# SciPy's eigsh is not slowed by it (measured at 20k vertices, k = 300: 16.3 s against 16.6 s).
os.environ.setdefault("OPENBLAS_THREAD_TIMEOUT", "4")

__version__ = "0.1.0"
