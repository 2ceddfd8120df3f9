"""A real Dask cluster for the command-line tests: ``dask scheduler`` and two ``dask worker``
processes on localhost, ended by their process ids (the fixture is in conftest.py)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def environment() -> dict:
    """This process's environment, with this checkout first on the workers' path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


class Cluster:
    """``dask scheduler`` and two ``dask worker`` processes on localhost (each in its own
    process group, ended by its id)."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.processes = []
        scheduler_file = folder / "scheduler.json"
        self._start([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                     "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file",
                     str(scheduler_file)], "scheduler")
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert time.monotonic() < deadline, "the scheduler did not start"
            time.sleep(0.1)
        time.sleep(0.2)
        self.address = json.loads(scheduler_file.read_text())["address"]
        for number in range(2):
            self._start([sys.executable, "-m", "distributed.cli.dask_worker", self.address,
                         "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                         "--name", f"worker-{number}"], f"worker-{number}")
        from distributed import Client

        self.client = Client(self.address, timeout="30s")
        self.client.wait_for_workers(2, timeout=60)

    def _start(self, command, name):
        with open(self.folder / f"{name}.log", "w") as log:
            self.processes.append(subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT,
                                                   env=environment(), start_new_session=True))

    def worker_pids(self) -> dict:
        return self.client.run(os.getpid)

    def close(self):
        self.client.close()
        for process in reversed(self.processes):  # workers (and their nannies) first
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGTERM)
        for process in self.processes:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
