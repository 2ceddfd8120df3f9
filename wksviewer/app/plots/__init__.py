"""The teaching figures drawn with matplotlib on a plain ``Figure``: no Qt here.

A dock wraps a figure in a Qt canvas and calls these functions; a command can draw the same
figures off screen (``Figure`` + ``savefig``). Each function returns what it drew, as arrays,
so tests compare it with what the core computes.

* :mod:`.signature`: paper Fig. 4, signatures against log energy (or log time).
* :mod:`.spectrum`: paper Fig. 3 and the filter banks of Sec. 1.3.
"""
