"""Issue 14, one test per class of fault: each failed on the code before the fix.

Every mesh file is written here, small. The commands run in-process through ``main`` (exit
status and stderr are what a user sees), or as a child process where the fault is one of
processes (interrupts, kills, pipes that block).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from wksviewer.cli import main
from wksviewer.core import load_mesh
from wksviewer.core.meshio import write_mesh
from wksviewer.core.shapes import bumpy_ellipsoid, ellipsoid, icosphere

from .interrupt import interruptible

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def files(tmp_path, monkeypatch):
    """Two small meshes (same vertex order), a ground truth, and a cache of this test's own."""
    monkeypatch.setenv("WKSVIEWER_CACHE_DIR", str(tmp_path / "cache"))
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    mesh = bumpy_ellipsoid(2)
    write_mesh(a, mesh)
    write_mesh(b, mesh.with_vertices(mesh.vertices * [1.0, 1.1, 0.9]))
    gt = tmp_path / "b.gt.txt"
    gt.write_text("".join(f"{i}\n" for i in range(mesh.n_vertices)))
    return {"a": a, "b": b, "gt": gt, "cache": tmp_path / "cache", "dir": tmp_path}


def run(args, capsys):
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def nothing_computed(files) -> bool:
    cache = files["cache"]
    return not cache.exists() or not any(cache.iterdir())


# ------------------------------------------------------------------------- 1, 2: outputs

#: Every command and every output flag: (command line with OUT for the output, output suffix).
OUTPUTS = {
    "descriptors -o": (["descriptors", "{a}", "{b}", "-o", "OUT"], ".npz"),
    "eval --csv": (["eval", "{a}", "{b}", "--k", "20", "--geodesic", "none", "--csv", "OUT"], ".csv"),
    "eval --plot": (["eval", "{a}", "{b}", "--k", "20", "--geodesic", "none", "--plot", "OUT"],
                    ".png"),
    "eval --gt, --csv": (["eval", "{a}", "{b}", "--gt", "{gt}", "--k", "20", "--geodesic", "none",
                          "--csv", "OUT"], ".csv"),
    "perturb -o": (["perturb", "{a}", "--kind", "noise", "-o", "OUT"], ".ply"),
}


def _link(files, kind, target, suffix):
    """An output path naming ``target``: itself, a symbolic link to it, or a hard link."""
    if kind == "path":
        return target
    link = files["dir"] / f"{kind}-to-{target.stem}{suffix}"
    if kind == "symlink":
        link.symlink_to(target)
    else:
        os.link(target, link)
    return link


@pytest.mark.parametrize("link", ["path", "symlink", "hardlink"])
@pytest.mark.parametrize("flag", sorted(OUTPUTS))
def test_class1_2_an_output_that_names_an_input_is_refused_before_any_work(files, capsys, flag,
                                                                           link):
    template, suffix = OUTPUTS[flag]
    inputs = [files["a"]] + ([files["gt"]] if "--gt" in flag else [])
    for target in inputs:
        if link == "path" and target.suffix != suffix and suffix != ".png":
            # the path itself: only where the command would write that very name
            if not (flag == "perturb -o" or target == files["gt"]):
                continue
        if link == "path" and suffix == ".png":
            continue  # a mesh path is not an image name: refused as a format instead (below)
        before = target.read_bytes()
        out = _link(files, link, target, suffix if link != "path" else "")
        args = [t.format(**{k: str(v) for k, v in files.items()}) if t != "OUT" else str(out)
                for t in template]
        code, err = run(args, capsys)
        assert code == 2, (flag, link, err)
        assert "is the input" in err and err.count("\n") == 1, err
        assert target.read_bytes() == before
        assert nothing_computed(files)
        if link != "path":
            out.unlink()


def test_class1_eval_csv_onto_the_mesh_itself_is_refused(files, capsys):
    before = files["a"].read_bytes()
    code, err = run(["eval", files["a"], files["b"], "--csv", files["a"]], capsys)
    assert code == 2 and "is the input" in err
    code, err = run(["eval", files["a"], files["b"], "--plot", files["a"]], capsys)
    assert code == 2  # not an image format, and the input: refused either way, before work
    assert files["a"].read_bytes() == before and nothing_computed(files)


def test_class2_perturb_refuses_a_map_that_would_land_on_its_input(files, capsys):
    # OUT.ply is new, but OUT.gt.txt, where the map goes, is a hard link to the source mesh
    os.link(files["a"], files["dir"] / "out.gt.txt")
    before = files["a"].read_bytes()
    code, err = run(["perturb", files["a"], "--kind", "noise", "-o", files["dir"] / "out.ply"],
                    capsys)
    assert code == 2 and "is the input" in err
    assert files["a"].read_bytes() == before and not (files["dir"] / "out.ply").exists()


# ------------------------------------------------------------------------- 3: interrupts

_HOOK = textwrap.dedent("""
    import os, sys, time
    sys.path.insert(0, {root!r})
    marker, at = sys.argv[1], int(sys.argv[2])
    real, calls = os.fsync, [0]
    def fsync(fd):  # every output reaches the disk through here, right before its rename
        calls[0] += 1
        if calls[0] == at:
            open(marker, "w").close()
            time.sleep(60)
        real(fd)
    os.fsync = fsync
    import numpy
    real_savez, real_write = numpy.savez, None
    from wksviewer.cli import main
    sys.exit(main(sys.argv[3:]))
""")


#: (command line, the output interrupted, which write it is)
INTERRUPTS = {
    "descriptors .npz": (["descriptors", "{a}", "-o", "{dir}/out.npz", "--k", "20",
                          "--no-cache"], "out.npz", 1),
    "eval .csv": (["eval", "{a}", "{b}", "--k", "20", "--no-cache", "--geodesic", "none",
                   "--refs", "random:20", "--csv", "{dir}/out.csv", "--plot", "{dir}/out.png"],
                  "out.csv", 1),
    "eval .png": (["eval", "{a}", "{b}", "--k", "20", "--no-cache", "--geodesic", "none",
                   "--refs", "random:20", "--csv", "{dir}/out.csv", "--plot", "{dir}/out.png"],
                  "out.png", 2),
    "perturb .ply": (["perturb", "{a}", "--kind", "noise", "-o", "{dir}/out.ply"], "out.ply", 1),
    "perturb .gt.txt": (["perturb", "{a}", "--kind", "noise", "-o", "{dir}/out.ply"],
                        "out.gt.txt", 2),
}


@pytest.mark.parametrize("case", sorted(INTERRUPTS))
def test_class3_ctrl_c_during_a_write_leaves_the_old_file_and_no_temporary(files, case):
    template, name, at = INTERRUPTS[case]
    old = files["dir"] / name
    old.write_bytes(b"the earlier good file\n")
    marker = files["dir"] / "writing"
    args = [t.format(**{k: str(v) for k, v in files.items()}) for t in template]
    child = subprocess.Popen([sys.executable, "-c", _HOOK.format(root=str(ROOT)), str(marker),
                              str(at)] + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             text=True, preexec_fn=interruptible)
    deadline = time.monotonic() + 120
    while not marker.exists() and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert marker.exists(), f"the write never went through an atomic writer: {child.stderr.read()}"
    child.send_signal(signal.SIGINT)
    assert child.wait(60) == 130
    assert old.read_bytes() == b"the earlier good file\n"
    assert not [p.name for p in files["dir"].iterdir() if p.name.startswith(".tmp-")]


# ------------------------------------------------------------------------- 4: killed cache writes

_KILLED_CACHE_WRITE = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, {root!r})
    import numpy
    marker = sys.argv[1]
    def savez(file, **arrays):  # half an archive, then the process dies mid-write
        file.write(b"PK" + bytes(1000))
        file.flush()
        open(marker, "w").close()
        time.sleep(60)
    numpy.savez = savez
    from wksviewer.core import compute_spectrum
    from wksviewer.core.shapes import bumpy_ellipsoid
    compute_spectrum(bumpy_ellipsoid(1), 5, cache=sys.argv[2])
""")


def test_class4_a_temporary_file_left_by_kill_9_is_removed_an_hour_later(tmp_path):
    cache = tmp_path / "cache"
    marker = tmp_path / "writing"
    child = subprocess.Popen([sys.executable, "-c", _KILLED_CACHE_WRITE.format(root=str(ROOT)),
                              str(marker), str(cache)])
    deadline = time.monotonic() + 120
    while not marker.exists() and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert marker.exists()
    child.send_signal(signal.SIGKILL)
    child.wait(30)
    left = [p for p in cache.iterdir() if p.name.startswith(".tmp-")]
    assert len(left) == 1  # what kill -9 leaves behind
    hour_ago = time.time() - 3700
    os.utime(left[0], (hour_ago, hour_ago))
    code = ("import sys; sys.path.insert(0, {root!r}); from wksviewer.core import compute_spectrum;"
            "from wksviewer.core.shapes import bumpy_ellipsoid;"
            "compute_spectrum(bumpy_ellipsoid(1), 5, cache={cache!r})").format(root=str(ROOT),
                                                                              cache=str(cache))
    subprocess.run([sys.executable, "-c", code], check=True)
    assert not left[0].exists()
    assert len(list(cache.glob("*.npz"))) == 1


# ------------------------------------------------------------------------- 7: numeric options

BAD_NUMBERS = [
    (["descriptors", "{a}", "-o", "{dir}/x.npz", "--variance", "nan"], "--variance", "from 1 to 50"),
    (["descriptors", "{a}", "-o", "{dir}/x.npz", "--variance", "inf"], "--variance", "from 1 to 50"),
    (["descriptors", "{a}", "-o", "{dir}/x.npz", "--variance", "1e-300"], "--variance",
     "from 1 to 50"),
    (["descriptors", "{a}", "-o", "{dir}/x.npz", "--energies", "100000"], "--energies",
     "from 1 to 1000"),
    (["descriptors", "{a}", "-o", "{dir}/x.npz", "--k", "0"], "--k", "from 1 to 10000"),
    (["eval", "{a}", "{b}", "--variance", "nan"], "--variance", "from 1 to 50"),
    (["eval", "{a}", "{b}", "--margin", "nan"], "--margin", "from 0 to 10"),
    (["eval", "{a}", "{b}", "--margin", "1e300"], "--margin", "from 0 to 10"),
    (["eval", "{a}", "{b}", "--max-percent", "inf"], "--max-percent", "from 0.01 to 100"),
    (["eval", "{a}", "{b}", "--seed", "-1"], "--seed", "from 0 to"),
    (["eval", "{a}", "{b}", "--seed", str(2 ** 80)], "--seed", "from 0 to"),
    (["perturb", "{a}", "--kind", "noise", "-o", "{dir}/p.ply", "--seed", str(2 ** 80)], "--seed",
     "from 0 to"),
]


@pytest.mark.parametrize("args, option, allowed", BAD_NUMBERS)
def test_class7_every_numeric_option_is_range_checked(files, capsys, args, option, allowed):
    args = [t.format(**{k: str(v) for k, v in files.items()}) for t in args]
    code, err = run(args, capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert option in err and allowed in err
    assert nothing_computed(files)


def test_class7_the_library_raises_value_error_for_the_same():
    from wksviewer.core import compute_descriptors, compute_spectrum, energy_grid

    spectrum = compute_spectrum(bumpy_ellipsoid(1), 10, cache=False)
    for value in (np.nan, np.inf, 1e-300, 0.0):
        with pytest.raises(ValueError, match="sigma_steps"):
            energy_grid(spectrum, sigma_steps=value)
        with pytest.raises(ValueError, match="sigma_steps"):
            compute_descriptors([spectrum], "wks", sigma_steps=value)
    with pytest.raises(ValueError, match="margin"):
        energy_grid(spectrum, margin=np.nan)
    with pytest.raises(ValueError, match="n_energies"):
        energy_grid(spectrum, n_energies=10 ** 6)


# ------------------------------------------------------------------------- 9: output paths

def test_class9_the_output_path_is_what_is_written_and_reported(files, capsys):
    folder = files["dir"] / "somewhere"
    folder.mkdir()
    code, err = run(["descriptors", files["a"], "--k", "20", "-o", folder], capsys)
    assert code == 2 and "is a folder" in err and not Path(f"{folder}.npz").exists()
    code, err = run(["descriptors", files["a"], "--k", "20", "-o", "/dev/full"], capsys)
    assert code == 2 and "not a regular file" in err and not Path("/dev/full.npz").exists()
    code, err = run(["descriptors", files["a"], "--k", "20", "-o", files["dir"] / "plain"], capsys)
    assert code == 0 and f"wrote {files['dir'] / 'plain.npz'}:" in err
    assert (files["dir"] / "plain.npz").exists()
    code, err = run(["eval", files["a"], files["b"], "--k", "20", "--plot", folder], capsys)
    assert code == 2 and "is a folder" in err and not Path(f"{folder}.png").exists()
    # perturb's output is a mesh: a folder is a folder there too, not "no extension"
    code, err = run(["perturb", files["a"], "--kind", "noise", "-o", folder], capsys)
    assert code == 2 and f"{folder}: is a folder" in err


# ------------------------------------------------------------------------- 10, 11: one line

def _one_triangle(path):
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    return path


def _book(path):
    """Three triangles on one edge (non-manifold)."""
    path.write_text("v 0 0 0\nv 0 0 1\nv 1 0 0\nv 0 1 0\nv -1 -1 0\n"
                    "f 1 2 3\nf 1 2 4\nf 1 2 5\n")
    return path


def test_class10_descriptors_say_in_one_line_when_spectra_share_no_range(files, capsys):
    cases = [[files["a"], "--k", "1"], [_one_triangle(files["dir"] / "t.obj")],
             [_book(files["dir"] / "book.obj"), "--k", "1"]]
    far = files["dir"] / "far.ply"  # a long thin ellipsoid's lowest eigenvalues lie far below
    write_mesh(far, ellipsoid(axes=(8.0, 0.5, 0.5), subdivisions=2))
    cases.append([files["a"], far, "--k", "2"])
    for case in cases:
        code, err = run(["descriptors", *case, "-o", files["dir"] / "x.npz"], capsys)
        assert code == 2, err
        assert err.strip().splitlines()[-1].startswith("wksviewer: error:"), err
        assert "Traceback" not in err


def test_class11_tracebacks_become_one_line_errors(files, capsys, tmp_path):
    tiny = _one_triangle(tmp_path / "tiny.obj")
    code, err = run(["perturb", tiny, "--kind", "sampling", "-o", tmp_path / "s.ply"], capsys)
    assert code == 2 and "decimation needs at least" in err
    assert f"wksviewer: error: {tiny}: has 1 faces" in err  # the path as typed, not its name
    huge = tmp_path / "huge.gt.txt"
    n = load_mesh(files["b"]).n_vertices
    huge.write_text("0\n" * (n - 1) + "99999999999999999999999\n")
    code, err = run(["eval", files["a"], files["b"], "--gt", huge], capsys)
    assert code == 2 and f"line {n}" in err and "not a vertex index" in err
    code, err = run(["eval", files["a"], files["b"], "--plot", tmp_path / "x.xyz"], capsys)
    assert code == 2 and ".xyz" in err and nothing_computed(files)
    big = tmp_path / "big.ply"
    from wksviewer.core.shapes import bumpy_torus

    write_mesh(big, bumpy_torus(9000))
    code, err = run(["descriptors", big, "--solver", "dense", "--no-cache", "-o",
                     tmp_path / "d.npz"], capsys)
    assert code == 2 and "GiB" in err and "dense" in err


# ------------------------------------------------------------------------- 12: hangs and memory

def test_class12_a_huge_declared_count_or_a_non_ply_is_refused_from_the_header(tmp_path):
    declared = tmp_path / "declared.ply"
    declared.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\n"
                         b"property double x\nproperty double y\nproperty double z\n"
                         b"element face 0\nproperty list uchar int vertex_indices\nend_header\n"
                         + bytes(100))
    with pytest.raises(Exception) as info:
        load_mesh(declared)
    assert "declares 1000000000 vertex" in str(info.value)
    sparse = tmp_path / "sparse.ply"
    with open(sparse, "wb") as out:
        out.truncate(20 * 2 ** 20)  # a sparse file of zeros: no PLY header at all
    with pytest.raises(Exception) as info:
        load_mesh(sparse)
    assert "does not start with 'ply'" in str(info.value)


def test_class12_k_beyond_the_vertices_is_capped_aloud(files, capsys):
    code, err = run(["descriptors", files["a"], "--k", "5000", "-o", files["dir"] / "x.npz"],
                    capsys)
    assert code == 0 and "--k 5000: the mesh has" in err and "computing those" in err


def test_class12_a_ground_truth_that_is_a_pipe_is_refused(files):
    fifo = files["dir"] / "truth.fifo"
    os.mkfifo(fifo)
    result = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(ROOT)!r});"
                             "from wksviewer.cli import main; sys.exit(main(sys.argv[1:]))",
                             "eval", str(files["a"]), str(files["b"]), "--gt", str(fifo)],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "not a regular file" in result.stderr


# ------------------------------------------------------------------------- 13: messages

def test_class13_messages_quote_the_file_and_say_what_is_wrong(files, capsys, tmp_path,
                                                               monkeypatch):
    zero = tmp_path / "zero.obj"
    zero.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 0 1 2\n")
    with pytest.raises(Exception, match=r"line 5: vertex index 0 \(OBJ counts from 1\)"):
        load_mesh(zero)
    beyond = tmp_path / "beyond.obj"
    beyond.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
    with pytest.raises(Exception, match="line 4: vertex index 7, but the file has 3 vertices"):
        load_mesh(beyond)
    huge = tmp_path / "huge.obj"
    huge.write_text("v 0 0 0\nv 1e200 0 0\nv 0 1e200 0\nf 1 2 3\n")
    code, err = run(["descriptors", huge, "-o", tmp_path / "x.npz"], capsys)
    assert code == 2 and "overflow" in err and "need 0 < k" not in err
    # a corrupt cache file: the warning is one of ours
    run(["descriptors", files["a"], "--k", "20", "-o", tmp_path / "y.npz"], capsys)
    for cached in files["cache"].glob("*.npz"):
        cached.write_bytes(b"garbage")
    code, err = run(["descriptors", files["a"], "--k", "20", "-o", tmp_path / "y.npz"], capsys)
    assert code == 0 and "wksviewer: warning: ignoring unusable spectrum cache" in err
    monkeypatch.delenv("WKSVIEWER_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    code, err = run(["descriptors", files["a"], "--k", "20", "-o", tmp_path / "z.npz"], capsys)
    assert code == 0 and "wksviewer: warning: XDG_CACHE_HOME=relative/cache is not an absolute" \
        in err


def test_class9_k_that_splits_a_repeated_eigenvalue_is_said(files, capsys):
    sphere = files["dir"] / "sphere.ply"
    write_mesh(sphere, icosphere(2))  # λ₁ = λ₂ = λ₃ (l = 1), then five equal ones (l = 2)
    code, err = run(["descriptors", sphere, "--k", "2", "-o", files["dir"] / "s.npz"], capsys)
    assert code == 0
    assert "wksviewer: warning:" in err and "repeated eigenvalue" in err and "1 more beyond" in err
    # the first of l = 2's five: the last two eigenvalues differ, the cut is still inside
    for _ in range(2):  # computed, then read from the cache
        code, err = run(["descriptors", sphere, "--k", "4", "-o", files["dir"] / "s.npz"],
                        capsys)
        assert code == 0
        assert "repeated eigenvalue" in err and "1 of it here, 4 more beyond" in err
    for whole in ("3", "8"):  # the whole cluster: nothing to say
        code, err = run(["descriptors", sphere, "--k", whole, "-o", files["dir"] / "s.npz"],
                        capsys)
        assert code == 0 and "repeated eigenvalue" not in err
