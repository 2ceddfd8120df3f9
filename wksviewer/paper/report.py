"""The reproduction report: ``index.html`` (every figure with the paper's caption, the data and
parameters used, our numbers beside the paper's, and whether the picture shows what the
caption claims) and ``numbers.json`` (every number of the page, for scripts and for checking
that two runs agree).

Both are written atomically. ``numbers.json`` holds no times, so two runs on the same data
with the same seed write the same file; the page ends with how long the run took.
"""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Sequence

import numpy as np

from ..core.files import atomic_write
from .figures import CAPTIONS, TITLES, FigureResult

__all__ = ["write_report", "report_numbers", "INDEX", "NUMBERS"]

INDEX = "index.html"
NUMBERS = "numbers.json"

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1400px; color: #222;
       line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { margin-top: 2.2em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.05em; margin-bottom: 0.3em; }
blockquote { margin: 0.5em 0 1em 0; padding: 0.4em 1em; border-left: 4px solid #8aa;
             background: #f4f7f7; font-style: italic; }
figure { margin: 0.5em 0 1.5em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.4em 0 0.8em 0; font-size: 0.9em; }
td, th { border: 1px solid #ddd; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
.verdict { background: #eef6ee; border: 1px solid #bcd9bc; padding: 0.5em 0.8em; }
.paper { background: #fff6e5; border: 1px solid #e5cf9f; padding: 0.5em 0.8em; }
.failed { background: #fbeaea; border: 1px solid #e0a9a9; padding: 0.5em 0.8em; }
nav a { margin-right: 1em; } .muted { color: #666; font-size: 0.9em; }
"""


def _plain(value):
    """JSON-ready: numpy scalars and arrays as Python numbers and lists, floats rounded to 6
    significant digits (the same on every run of the same data), NaN and ∞ as null."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return float(f"{value:.6g}") if np.isfinite(value) else None  # JSON has no NaN
    return value


def report_numbers(results: Sequence[FigureResult], settings, datasets) -> dict:
    """Everything ``numbers.json`` holds."""
    return _plain({
        "settings": settings.__dict__,
        "datasets": {d.key: d.title for d in datasets},
        "figures": [{"figure": r.number, "dataset": r.dataset, "image": r.image, "data": r.data,
                     "parameters": r.parameters, "numbers": r.numbers, "paper": r.paper,
                     "verdict": r.verdict} for r in results],
    })


def _rows(records: list) -> str:
    """A list of dicts as one table: a header of their keys, a row each."""
    keys = list(dict.fromkeys(k for record in records for k in record))
    head = "".join(f"<th>{html.escape(str(k))}</th>" for k in keys)
    body = "".join("<tr>" + "".join(f"<td>{_cell(r.get(k, ''))}</td>" for k in keys) + "</tr>"
                   for r in records)
    return f"<table><tr>{head}</tr>{body}</table>"


def _cell(value) -> str:
    if isinstance(value, dict):
        return _table(value)
    if isinstance(value, (list, tuple)) and value and all(isinstance(v, dict) for v in value):
        return _rows(list(value))
    if isinstance(value, (list, tuple)):
        if len(value) > 12 and all(isinstance(v, (int, float)) for v in value):
            return f"<span class='muted'>{len(value)} values (in {NUMBERS})</span>"
        return "<br>".join(_cell(v) for v in value) if any(isinstance(v, str) for v in value) \
            else html.escape(", ".join(_number(v) for v in value))
    return html.escape(_number(value))


def _number(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _table(rows: dict) -> str:
    body = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{_cell(v)}</td></tr>"
                   for k, v in rows.items() if k != "curve")
    return f"<table>{body}</table>"


def _section(number: int, results: list[FigureResult], failures: dict, titles: dict) -> str:
    parts = [f"<h2 id='fig{number}'>Fig. {number}. {html.escape(TITLES[number])}</h2>",
             f"<blockquote>{html.escape(CAPTIONS[number])}</blockquote>"]
    for result in results:
        label = titles[result.dataset]
        parts.append(f"<h3>On {html.escape(label)}</h3>")
        parts.append(f"<figure><img src='{html.escape(result.image)}' alt='Fig. {number} on "
                     f"{html.escape(label)}'><figcaption class='muted'>{html.escape(result.image)}"
                     "</figcaption></figure>")
        parts.append(f"<p class='verdict'><b>Does it show what the caption claims?</b> "
                     f"{html.escape(result.verdict)}</p>")
        if result.paper:
            parts.append("<div class='paper'><b>The paper's figure beside ours</b>"
                         f"{_table(result.paper)}</div>")
        parts.append("<b>Data</b><ul>" + "".join(f"<li>{html.escape(str(d))}</li>"
                                                 for d in result.data) + "</ul>")
        parts.append(f"<b>Parameters</b>{_table(result.parameters)}")
        parts.append(f"<b>Numbers</b>{_table(result.numbers)}")
    for key, message in failures.get(number, []):
        parts.append(f"<p class='failed'><b>Not made on {html.escape(titles[key])}:</b> "
                     f"{html.escape(message)}</p>")
    return "\n".join(parts)


def write_report(out, results: Sequence[FigureResult], settings, datasets,
                 failures: Sequence[tuple[int, str, str]] = (), timing: str = "") -> Path:
    """Write ``index.html`` and ``numbers.json`` into ``out``; returns the page's path.

    ``failures`` = [(figure, data set key, message)] are shown where the figure would be;
    ``timing`` is a line at the end of the page.
    """
    out = Path(out)
    titles = {d.key: d.title for d in datasets}
    numbers = sorted({r.number for r in results} | {f[0] for f in failures})
    by_figure: dict[int, list] = {}
    for failure in failures:
        by_figure.setdefault(failure[0], []).append((failure[1], failure[2]))
    nav = " ".join(f"<a href='#fig{n}'>Fig. {n}</a>" for n in numbers)
    sections = [_section(n, [r for r in results if r.number == n], by_figure, titles)
                for n in numbers]
    data_rows = "".join(f"<li>{html.escape(d.key)}: {html.escape(d.title)}</li>"
                        for d in datasets)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>The Wave Kernel Signature, reproduced</title>
<style>{_STYLE}</style></head><body>
<h1>The Wave Kernel Signature (Aubry, Schlickewei, Cremers 2011): every figure, reproduced</h1>
<p>Made by <code>wksviewer paper</code> with the viewer's own code: spectra, descriptors, hit
rates (those of <code>wksviewer eval</code>) and perturbations from its core, pictures from the
app's plot functions and scene, rendered off screen. Each figure shows the paper's caption,
our picture on each data set, whether it shows what the caption claims (measured, in one
sentence), the paper's number beside ours where it gives one, and the data and parameters
used. All numbers are also in <a href="{NUMBERS}">{NUMBERS}</a>.</p>
<p><b>Parameters:</b> {html.escape(settings.describe())}.</p>
<p><b>Data:</b></p><ul>{data_rows}</ul>
<nav>{nav}</nav>
{''.join(sections)}
<hr><p class="muted">{html.escape(timing)}</p>
</body></html>
"""
    with atomic_write(out / NUMBERS, "w", encoding="utf-8") as handle:
        json.dump(report_numbers(results, settings, datasets), handle, indent=1,
                  ensure_ascii=False, allow_nan=False)
        handle.write("\n")
    with atomic_write(out / INDEX, "w", encoding="utf-8") as handle:
        handle.write(page)
    return out / INDEX
