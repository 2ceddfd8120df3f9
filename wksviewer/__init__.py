"""wksviewer: see and touch the Wave Kernel Signature (Aubry, Schlickewei & Cremers 2011)."""

import os

# Both settings below are read when numpy (and its OpenBLAS) loads, so they take effect where
# wksviewer is imported before numpy: the app, the command line, the benchmarks. Elsewhere
# only the speed differs. A value the user set is kept.
#
# OpenBLAS's idle threads spin for 2^28 cycles (about 0.1 s) after every call before they
# sleep. The fast eigensolver's block solves run on both cores between BLAS calls and lost
# one of them to the spinning thread: 25 ms per block of 16 solves against 40 ms (50k vertices).
# SciPy's eigsh is not slowed by it (measured at 20k vertices, k = 300: 16.3 s against 16.6 s).
os.environ.setdefault("OPENBLAS_THREAD_TIMEOUT", "4")
# numpy asks the kernel for transparent huge pages for every large array. Where the kernel
# must compact memory to find them (its default "defrag=madvise"), a fresh array costs far
# more than its 4 KiB pages: measured on the 2-core VM, 0.5–1.2 s against 0.17 s to allocate
# and fill 440 MB, the fast eigensolver's basis at 50k vertices, with no difference in the
# speed of the matrix products on it afterwards.
os.environ.setdefault("NUMPY_MADVISE_HUGEPAGE", "0")

__version__ = "0.1.0"
