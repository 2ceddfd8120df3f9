"""The command line's progress bar in a log (stderr not a terminal): a line per tenth and one
per new step, never one per count of a step (stranger F7: the steps below 10 % — ordering,
factorizing, the kernels' compile — were not said at all)."""

from __future__ import annotations

import io

from wksviewer.cli._common import TextProgress


def test_a_log_gets_every_step_and_a_line_per_tenth():
    stream = io.StringIO()
    bar = TextProgress("A", stream)
    bar(0.0, "building Laplacian")
    bar(0.02, "ordering 8346 unknowns (METIS)")
    bar(0.021, "factorizing L - σM (SuperLU)")
    for m in range(16, 400, 16):
        bar(0.03 + m / 10000, f"block Krylov: basis {m} (0 of 300 eigenpairs converged)")
    bar(0.5, "block Krylov: basis 700 (150 of 300 eigenpairs converged)")
    bar.done("300 eigenpairs certified")
    lines = stream.getvalue().splitlines()
    said = [line.split("s ", 1)[1] for line in lines]
    assert said[:4] == ["building Laplacian", "ordering 8346 unknowns (METIS)",
                        "factorizing L - σM (SuperLU)",
                        "block Krylov: basis 16 (0 of 300 eigenpairs converged)"]
    assert "block Krylov: basis 700 (150 of 300 eigenpairs converged)" in said  # a new tenth
    assert said[-1] == "300 eigenpairs certified"
    assert len(lines) == 6  # not the 23 other counts of the first tenth
