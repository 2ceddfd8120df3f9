"""Outputs are written whole or not at all, and never over an input under another name."""

from __future__ import annotations

import os

import pytest

from wksviewer.core.files import OutputError, atomic_write, check_output, same_file


def test_same_file_by_path_symlink_and_hard_link(tmp_path):
    source = tmp_path / "a.obj"
    source.write_text("v 0 0 0\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "link.obj").symlink_to(source)
    os.link(source, tmp_path / "hard.obj")
    assert same_file(source, tmp_path / "sub" / ".." / "a.obj")
    assert same_file(source, tmp_path / "link.obj")
    assert same_file(source, tmp_path / "hard.obj")
    (tmp_path / "other.obj").write_text("v 0 0 0\n")
    assert not same_file(source, tmp_path / "other.obj")
    assert not same_file(source, tmp_path / "missing.obj")


@pytest.mark.parametrize("name", ["a.obj", "link.obj", "hard.obj"])
def test_an_output_that_is_an_input_is_refused(tmp_path, name):
    source = tmp_path / "a.obj"
    source.write_text("v 0 0 0\n")
    (tmp_path / "link.obj").symlink_to(source)
    os.link(source, tmp_path / "hard.obj")
    with pytest.raises(OutputError, match=r"is the input .*a\.obj.*\(-o\)"):
        check_output(tmp_path / name, [source], "-o")


def test_folders_devices_and_missing_folders_are_refused(tmp_path):
    with pytest.raises(OutputError, match="is a folder"):
        check_output(tmp_path, [])
    with pytest.raises(OutputError, match="not a regular file"):
        check_output("/dev/null", [])
    with pytest.raises(OutputError, match="does not exist"):
        check_output(tmp_path / "nope" / "x.csv", [])
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="not a regular file"):
        check_output(fifo, [])
    assert check_output(tmp_path / "new.csv", [tmp_path / "a.obj"]) == tmp_path / "new.csv"


def test_a_write_that_fails_midway_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("the good old content\n")
    with pytest.raises(RuntimeError):
        with atomic_write(path, "w") as out:
            out.write("half of the new")
            raise RuntimeError("disk gone")
    assert path.read_text() == "the good old content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_a_cancel_asked_while_the_last_part_was_written_leaves_the_old_file(tmp_path):
    """A job's cancel that comes after its last check, while the file's end is written, must
    not be followed by the new file replacing the old one (stranger F10: 5 of 5 CSV exports
    cancelled at once replaced the file)."""
    from wksviewer.core.progress import Cancelled

    path = tmp_path / "out.txt"
    path.write_text("the good old content\n")
    asked = []
    with pytest.raises(Cancelled):
        with atomic_write(path, "w", lambda: bool(asked)) as out:
            out.write("all of the new")
            asked.append(True)  # Cancel pressed now
    assert path.read_text() == "the good old content\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]
    with atomic_write(path, "w", lambda: False) as out:
        out.write("new")
    assert path.read_text() == "new"


def test_a_finished_write_replaces_the_file_keeping_its_mode_and_writes_through_a_link(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old\n")
    path.chmod(0o640)
    with atomic_write(path, "w") as out:
        out.write("new\n")
    assert path.read_text() == "new\n" and (path.stat().st_mode & 0o777) == 0o640
    link = tmp_path / "link.txt"
    link.symlink_to(path)
    with atomic_write(link, "w") as out:
        out.write("through\n")
    assert link.is_symlink() and path.read_text() == "through\n"
    fresh = tmp_path / "fresh.txt"
    with atomic_write(fresh, "w") as out:
        out.write("x")
    mask = os.umask(0)
    os.umask(mask)
    assert (fresh.stat().st_mode & 0o777) == 0o666 & ~mask


def test_a_new_file_gets_the_umask_s_mode_without_the_umask_being_changed(tmp_path, monkeypatch):
    # reading the umask by setting it would, for an instant, change the mode of files that the
    # app's other threads create; the writer reads it where the system says it
    previous = os.umask(0o027)
    try:
        calls = []
        real_umask = os.umask
        monkeypatch.setattr(os, "umask", lambda mask: calls.append(mask) or real_umask(mask))
        fresh = tmp_path / "fresh.txt"
        with atomic_write(fresh, "w") as out:
            out.write("x")
        assert (fresh.stat().st_mode & 0o777) == 0o640
        if os.path.exists("/proc/self/status"):
            assert calls == []
    finally:
        os.umask(previous)
