"""``turnout compare --scheduler``: the runs on a Dask cluster started apart from turnout.

A ``dask scheduler`` on 127.0.0.1 (a free port it picks itself, read from its scheduler file)
and one stock ``dask worker`` run as processes of their own, each in its own process group;
``turnout compare`` runs as a third. The fixture stops both groups on every exit path (SIGTERM,
then SIGKILL), and should the test process itself be killed, the scheduler ends after
``--idle-timeout`` and the worker after ``--death-timeout`` without it.

The smallest honest comparison: ``--quick`` with two formulations and no cut-off study (~20
s on 2 cores; the whole ``--quick``, 15 runs, takes minutes, most of it compiling).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import turnout

BIN = Path(sys.executable).parent
START_S = 60.0


def _stop(process: subprocess.Popen[bytes]) -> None:
    """End ``process``'s group (the worker's nanny and its worker process): SIGTERM, and
    SIGKILL to what is left of it after 10 s."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            break
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and _group_alive(process):
            time.sleep(0.1)
        if not _group_alive(process):
            break
    process.wait(10)


def _group_alive(process: subprocess.Popen[bytes]) -> bool:
    process.poll()  # reap the leader, so that a dead one does not count as alive
    try:
        os.killpg(process.pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.fixture
def scheduler(tmp_path: Path, request: pytest.FixtureRequest) -> Iterator[str]:
    """The address ``tcp://127.0.0.1:PORT`` of a running scheduler with one stock worker."""
    from distributed import Client

    file = tmp_path / "scheduler.json"

    def start(name: str, *args: str) -> subprocess.Popen[bytes]:
        log = open(tmp_path / f"{name}.log", "wb")  # closed by the finalizer
        process = subprocess.Popen(
            [str(BIN / "dask"), *args], stdout=log, stderr=subprocess.STDOUT,
            start_new_session=True,  # its own process group, stopped as one
        )  # fmt: skip
        request.addfinalizer(lambda: (_stop(process), log.close()))
        return process

    start(
        "scheduler", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
        "--scheduler-file", str(file), "--idle-timeout", "600",
    )  # fmt: skip
    deadline = time.monotonic() + START_S
    while not file.is_file() and time.monotonic() < deadline:
        time.sleep(0.1)
    address = json.loads(file.read_text())["address"]
    assert address.startswith("tcp://127.0.0.1:")
    start(
        "worker", "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
        "--local-directory", str(tmp_path / "worker"), "--death-timeout", "60",
    )  # fmt: skip
    with Client(address, timeout="20s") as client:
        client.wait_for_workers(1, timeout=START_S)
    yield address


def _runs_on(address: str) -> int:
    """How many ``run_task`` tasks the scheduler at ``address`` has seen finish."""
    from distributed import Client

    def count(dask_scheduler: Any) -> int:  # runs on the scheduler
        prefix = dask_scheduler.task_prefixes.get("run_task")
        return 0 if prefix is None else int(prefix.state_counts.get("memory", 0))

    with Client(address, timeout="20s") as client:
        return int(client.run_on_scheduler(count))


def compare(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(BIN / "turnout"), "compare", "--quick", "--cutoffs", "", *args],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip


def test_compare_on_a_running_scheduler(scheduler: str, tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = compare("--formulations", "fe,corunning", "--scheduler", scheduler, "--out",
                   str(out), "--json")  # fmt: skip
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert [r["label"] for r in data["runs"]] == ["through-fe", "through-corunning"]
    for run in data["runs"]:
        assert run["complete"] and not run["reused"]
        assert Path(run["output"]) == out / f"{run['label']}.nc"
        assert turnout.Result.load(run["output"]).complete
    report = Path(data["report"])
    assert report == out / "report.html"
    text = report.read_text(encoding="utf-8")
    assert "through-fe" in text and "through-corunning" in text and "PARTIAL" not in text
    assert (out / "agreement.json").is_file()
    assert _runs_on(scheduler) == 2  # there, not on a local cluster
    # the stock worker is daemonic: the cosim runs' track process is refused before any run
    refused = compare("--formulations", "cosim", "--scheduler", scheduler, "--out",
                      str(tmp_path / "cosim"))  # fmt: skip
    assert refused.returncode == 2, refused.stderr
    (line,) = refused.stderr.strip().splitlines()
    assert "scheduler" in line and "DASK_DISTRIBUTED__WORKER__DAEMON=False" in line
    assert not list((tmp_path / "cosim").glob("*.nc"))
