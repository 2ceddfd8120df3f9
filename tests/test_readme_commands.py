"""The README's first command works where the system Python is externally managed (PEP 668).

Debian and Ubuntu mark their system Python so that `pip install` outside a virtual environment
is refused. The README's command makes the project's own `.venv`; this test runs it, as written,
with such a Python as `python3` (Debian's /usr/bin/python3 here), on a copy of the repository,
with `wksviewer --help` in place of opening the window.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CANDIDATES = ("/usr/bin/python3",)


def _externally_managed_python() -> str | None:
    for candidate in CANDIDATES:
        if not os.access(candidate, os.X_OK):
            continue
        stdlib = subprocess.run([candidate, "-c", "import sysconfig; print(sysconfig.get_path('stdlib'))"],
                                capture_output=True, text=True).stdout.strip()
        if stdlib and (Path(stdlib) / "EXTERNALLY-MANAGED").exists():
            return candidate
    return None


def _first_command() -> str:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Two commands.*?```sh\n(.*?)\n```", text, re.S)
    assert block, "the README has no 'Two commands' section with a sh block"
    return block.group(1).split("#", 1)[0].strip()


def test_first_command_makes_a_venv_and_never_pip_installs_into_the_system():
    command = _first_command()
    assert "venv" in command and command.rstrip().endswith("wksviewer")
    assert not re.match(r"^\s*pip\b", command), "a bare pip install fails under PEP 668"


@pytest.mark.skipif(_externally_managed_python() is None,
                    reason="no externally managed system Python here (PEP 668)")
def test_first_command_works_with_an_externally_managed_python(tmp_path):
    python = _externally_managed_python()
    copy = tmp_path / "wksviewer"
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    for name in files:
        if (ROOT / name).is_file():
            (copy / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, copy / name)
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "python3").symlink_to(python)
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}
    env.pop("PYTHONPATH", None)
    env.pop("VIRTUAL_ENV", None)
    # the test means something only if the plain install is refused here
    refused = subprocess.run(["python3", "-m", "pip", "install", "--dry-run", "-e", "."],
                             cwd=copy, env=env, capture_output=True, text=True)
    assert refused.returncode != 0 and "externally" in (refused.stdout + refused.stderr).lower()
    command = _first_command().replace(".venv/bin/wksviewer", ".venv/bin/wksviewer --help")
    result = subprocess.run(["bash", "-c", command], cwd=copy, env=env, capture_output=True,
                            text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "usage: wksviewer" in result.stdout
