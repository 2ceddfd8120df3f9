"""The paper's eight figures, reproduced from our data with the project's own code.

``wksviewer paper -o OUTDIR`` (and Help → Reproduce the paper's figures in the app) renders
each figure of Aubry, Schlickewei & Cremers (2011) on the bundled demo and, with ``--data DIR``,
on research meshes in the layout of ``../shared/data``, and writes ``OUTDIR/index.html``: every
figure with the paper's caption, the parameters and the data used, our numbers and the paper's.

* :mod:`.data`: which meshes each figure uses (the demo critter and its poses, or a folder of
  shapes in several poses).
* :mod:`.workbench`: meshes, spectra (through the core's cache), descriptors and perturbed
  copies, each made once per run.
* :mod:`.points`: the points the figures show (a point on a leg, four points for Fig. 1, …).
* :mod:`.render`: off-screen pictures with the app's scene code.
* :mod:`.figures`: one function per figure; each returns a :class:`~.figures.FigureResult`.
* :mod:`.report`: ``index.html`` and ``numbers.json``.
* :mod:`.run`: all of it, with progress and cancel.

Numbers come from the core's one path: :func:`~wksviewer.core.spectrum.compute_spectrum`,
:func:`~wksviewer.core.descriptors.compute_descriptors`, :mod:`wksviewer.core.evaluation`
(Fig. 8 is what ``wksviewer eval`` computes) and :mod:`wksviewer.core.perturb`.
"""
