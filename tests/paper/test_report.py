"""The report: the same data and seed give the same pictures and numbers; the page loads in a
real headless browser with every image and no console error; cancel stops a run."""

from __future__ import annotations

import json
import shutil

import pytest

from wksviewer.core.progress import Cancelled
from wksviewer.paper.report import INDEX, NUMBERS
from wksviewer.paper.run import reproduce

from .chromium import find_chromium, open_page
from .conftest import SMALL


#: Figures run again for the determinism check. Fig. 8 (45 evaluations, a minute or two on
#: a busy machine) is left out; its numbers come from seeded perturbations and evaluate_pair.
AGAIN = (1, 2, 3, 4, 5, 6, 7)


def test_the_same_data_and_seed_give_the_same_pictures_and_numbers(reproduction, small_dataset,
                                                                   tmp_path):
    first, made = reproduction
    again = reproduce(tmp_path, [small_dataset], figures=AGAIN, settings=SMALL)
    assert again.failures == made.failures == []
    for result in again.results:
        assert (tmp_path / result.image).read_bytes() == (first / result.image).read_bytes(), \
            result.image
    ours = json.loads((tmp_path / NUMBERS).read_text())["figures"]
    theirs = [f for f in json.loads((first / NUMBERS).read_text())["figures"]
              if f["figure"] in AGAIN]
    assert ours == theirs


def test_the_page_shows_every_figure_with_caption_numbers_and_the_papers_figures(reproduction):
    out, made = reproduction
    page = (out / INDEX).read_text()
    for result in made.results:
        assert f"src='{result.image}'" in page
        assert f"id='fig{result.number}'" in page
    assert "Schrödinger" in page and "63 %" in page and "87 %" in page
    assert page.count("Does it show what the caption claims?") == len(made.results)
    numbers = json.loads((out / NUMBERS).read_text())
    eight = next(f for f in numbers["figures"] if f["figure"] == 8)
    assert "standard error" in eight["numbers"]["left"]["wks"]


def test_the_page_loads_in_headless_chromium_with_every_image_and_no_console_error(
        reproduction, tmp_path):
    if find_chromium() is None:
        pytest.skip("chromium is not installed (tests/run installs it as root: apt-get install "
                    "chromium)")
    out, made = reproduction
    report = open_page(out / INDEX)
    (tmp_path / "report-page.png").write_bytes(report.screenshot)
    assert report.title.startswith("The Wave Kernel Signature")
    assert len(report.images) == len(made.results)
    assert report.broken_images == []
    assert report.console == []
    assert report.screenshot[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_missing_image_is_what_the_browser_check_catches(reproduction, tmp_path):
    if find_chromium() is None:
        pytest.skip("chromium is not installed")
    out, made = reproduction
    for result in made.results:
        shutil.copy(out / result.image, tmp_path / result.image)
    page = tmp_path / INDEX
    page.write_text((out / INDEX).read_text().replace("src='fig1-", "src='missing-fig1-"))
    report = open_page(page)
    assert len(report.broken_images) == 1
    assert any("ERR_FILE_NOT_FOUND" in message for message in report.console)


def test_cancel_stops_the_run_before_the_page_is_written(small_dataset, tmp_path):
    calls = []

    def cancel():
        calls.append(1)
        return len(calls) > 3

    with pytest.raises(Cancelled):
        reproduce(tmp_path, [small_dataset], settings=SMALL, cancel=cancel)
    assert not (tmp_path / INDEX).exists()
    assert not list(tmp_path.glob(".tmp-*"))


def test_a_figure_that_cannot_be_made_is_reported_in_its_place(tmp_path, small_data):
    from wksviewer.paper.data import folder_dataset

    broken = tmp_path / "data" / "broken-shape"
    broken.mkdir(parents=True)
    for name in ("1.obj", "2.obj"):
        (broken / name).write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\n")
    dataset = folder_dataset(tmp_path / "data")
    out = tmp_path / "out"
    out.mkdir()
    made = reproduce(out, [dataset], figures=[3], settings=SMALL)
    assert made.results == []
    (number, key, message), = made.failures
    assert number == 3 and key == "data" and "1.obj" in message
    assert "Not made on" in (out / INDEX).read_text()
