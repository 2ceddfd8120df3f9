"""``wksviewer paper``: a run on the demo and a data folder writes the page; bad options are one
line each."""

from __future__ import annotations

import json

import pytest

from wksviewer.cli import main

from ..paper.conftest import write_small_data


@pytest.fixture(scope="module")
def small_data(tmp_path_factory):
    return write_small_data(tmp_path_factory.mktemp("cli-paper-data"))


def test_paper_writes_the_figure_on_the_demo_and_the_data(small_data, tmp_path, capsys):
    out = tmp_path / "report"  # made by the command
    assert main(["paper", "-o", str(out), "--data", str(small_data), "--figures", "3",
                 "--k", "20", "--energies", "30"]) == 0
    err = capsys.readouterr().err
    assert "paper [" in err and f"wrote {out / 'index.html'}" in err and "The run took" in err
    numbers = json.loads((out / "numbers.json").read_text())
    assert [(f["figure"], f["dataset"]) for f in numbers["figures"]] == [(3, "demo"),
                                                                         (3, "data")]
    assert numbers["settings"]["k"] == 20
    assert (out / "fig3-demo.png").is_file() and (out / "fig3-data.png").is_file()
    demo = numbers["figures"][0]["numbers"]
    assert demo["critter (the bundled demo)"]["poses"] == 6


@pytest.mark.parametrize("arguments, message", [
    (["--figures", "9"], "--figures: '9' is not a figure of the paper"),
    (["--figures", ","], "--figures: name at least one figure"),
    (["--seed", "-1"], "--seed must be"),
    (["--k", "0"], "--k must be"),
    (["--margin", "20"], "--margin must be"),
    (["--data", "/nonexistent/folder"], "is not a folder"),
])
def test_bad_options_are_one_line(arguments, message, tmp_path, capsys):
    assert main(["paper", "-o", str(tmp_path / "out"), *arguments]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("wksviewer: error: ") and message in err[0]


def test_an_output_that_is_a_file_or_inside_the_data_is_refused(small_data, tmp_path, capsys):
    afile = tmp_path / "a-file"
    afile.write_text("x")
    assert main(["paper", "-o", str(afile)]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert main(["paper", "-o", str(small_data / "report"), "--data", str(small_data)]) == 2
    assert "inside the data folder" in capsys.readouterr().err
    assert not (small_data / "report").exists()
