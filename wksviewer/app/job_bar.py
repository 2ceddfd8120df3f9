"""The running jobs in the status bar: what each is doing, one progress bar for all, and
Cancel. Runs a job, relays its warnings, and releases it when it has finished."""

from __future__ import annotations

from typing import Callable

from qtpy.QtWidgets import QLabel, QProgressBar, QPushButton, QStatusBar

from .workers import Job

__all__ = ["JobBar", "WARNING_MS"]

#: How long a job's warning stays in the status bar (ms).
WARNING_MS = 15000
#: The status bar's message from Cancel until the last job has ended.
CANCELLING = "Cancelling…"
#: Characters of the jobs' line in the status bar, and the fewest one job is given of them.
LINE_LENGTH = 150
MIN_SHARE = 40


def _shortened(text: str, length: int) -> str:
    """``text`` in at most ``length`` characters: its start and its end, "…" between."""
    if len(text) <= length:
        return text
    head = min(32, length // 2)
    start, end = text[:head], text[len(text) - (length - head - 3):]
    # at word boundaries where there are some: "A: spectrum of x.obj … (compiled once)"
    if " " in start[head // 2:]:
        start = start[:start.rindex(" ")]
    if " " in end[:len(end) // 2]:
        end = end[end.index(" ") + 1:]
    return start + " … " + end


class JobBar:
    """The status bar's job widgets (hidden while nothing runs) and the list of jobs.

    Parameters
    ----------
    bar : QStatusBar
    on_warning : callable(text)
        Where a job's warnings go (the status bar's message, usually).
    """

    def __init__(self, bar: QStatusBar, on_warning: Callable[[str], None]):
        self.jobs: list[Job] = []
        self.on_warning = on_warning
        self.progress_bar = QProgressBar(bar)
        self.progress_bar.setRange(0, 1000)
        self.progress_bar.setFixedWidth(220)
        self.progress_bar.setTextVisible(True)
        self.progress_label = QLabel(bar)
        self.cancel_button = QPushButton("Cancel", bar)
        self.cancel_button.setToolTip("Stop the running computations (Esc stops nothing else)")
        self.cancel_button.clicked.connect(self.cancel_all)
        self.bar = bar
        for widget in (self.progress_label, self.progress_bar, self.cancel_button):
            bar.addPermanentWidget(widget)
            widget.setVisible(False)

    def run(self, job: Job, text=None) -> Job:
        """Start ``job`` and show it (``text``, if given, becomes its label); its warnings go
        to ``on_warning``, and once it has finished it is released."""
        if text:
            job.label = text
        self.jobs.append(job)
        job.progressed.connect(lambda *_: self.update())
        job.warned.connect(lambda message, job=job: self.on_warning(f"{job.label}: {message}"))
        job.finished.connect(lambda job=job: self._finished(job))
        job.start()
        self.update()
        return job

    def _finished(self, job: Job) -> None:
        if job in self.jobs:
            self.jobs.remove(job)
        job.deleteLater()  # with it go its connections and the closures they hold
        if not any(j.running for j in self.jobs) and self.bar.currentMessage() == CANCELLING:
            self.bar.showMessage("Cancelled", 3000)  # not "Cancelling…" after the end
        self.update()

    def update(self) -> None:
        running = [j for j in self.jobs if j.running]
        for widget in (self.progress_label, self.progress_bar, self.cancel_button):
            widget.setVisible(bool(running))
        if not running:
            return
        fraction = sum(j.fraction for j in running) / len(running)
        self.progress_bar.setValue(int(1000 * fraction))
        parts = [f"{j.label}{': ' + j.message if j.message else ''}" for j in running]
        # each job its share of the line, shortened in the middle: its name's start and its
        # step's end stay readable (one cut at 140 characters hid B's whole job behind A's)
        share = max(MIN_SHARE, LINE_LENGTH // len(parts) - 3)
        self.progress_label.setText(" · ".join(_shortened(part, share) for part in parts))
        self.progress_label.setToolTip("\n".join(parts))

    def cancel_all(self) -> None:
        """Cancel every running job; what is on screen stays."""
        for job in list(self.jobs):
            job.cancel()
        self.bar.showMessage(CANCELLING, 3000)
