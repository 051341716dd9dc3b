"""Killed at any moment, the commands leave a consistent output: a folder that is the old one
or the new one, never a mix, and a sweep that keeps every finished row."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from helpers import require

from satrise_drake.outputs.files import MARKER
from satrise_drake.outputs.report import RUN_FILES

pytestmark = pytest.mark.slow

COMMAND = [sys.executable, "-m", "satrise_drake.cli"]


def simulate(out, duration, **kwargs):
    return subprocess.Popen([*COMMAND, "simulate", "--controller", "pid-antiwindup", "--duration",
                             str(duration), "--steady-from", str(duration / 2), "--out", str(out),
                             "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            **kwargs)


def consistent(out) -> float:
    """The duration of the complete run the folder holds (its summary and its log agree)."""
    assert sorted(os.listdir(out)) == sorted((*RUN_FILES, MARKER)), os.listdir(out)
    summary = json.loads((out / "summary.json").read_text())
    t = np.load(out / "log.npz")["t"]
    assert t[-1] == pytest.approx(summary["duration_s"])
    return summary["duration_s"]


def test_a_simulate_killed_while_it_replaces_a_folder_leaves_the_old_or_the_new(tmp_path):
    out = tmp_path / "out"
    assert simulate(out, 0.1).wait(timeout=120) == 0
    assert consistent(out) == pytest.approx(0.1)
    start = time.perf_counter()
    assert simulate(out, 0.3).wait(timeout=120) == 0
    whole = time.perf_counter() - start
    seen = set()
    for k in range(16):  # kills spread over the command's last half, where it writes
        duration = 0.1 if k % 2 else 0.3
        process = simulate(out, duration)
        time.sleep(whole * (0.5 + 0.6 * k / 16))
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=60)
        seen.add(round(consistent(out), 3))
    assert seen <= {0.1, 0.3}
    # The staging folders of the killed processes go with the next write beside them.
    assert simulate(out, 0.1).wait(timeout=120) == 0
    assert consistent(out) == pytest.approx(0.1)
    assert [name for name in os.listdir(tmp_path) if name.startswith(".out.")] == []


def handles(pid: int, signum: int) -> bool:
    """Whether process ``pid`` has installed a handler for ``signum`` (its SigCgt mask)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            caught = next(line for line in f if line.startswith("SigCgt:"))
    except (OSError, StopIteration):
        return False
    return bool(int(caught.split()[1], 16) >> (signum - 1) & 1)


def loaded(pid: int, library: str) -> bool:
    """Whether process ``pid`` has mapped ``library`` (it imported it)."""
    try:
        with open(f"/proc/{pid}/maps") as f:
            return library in f.read()
    except OSError:
        return False


def wait_for(condition, timeout=120.0):
    """Polls ``condition`` (a readiness signal of the process under test) until true."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "the process never got ready"
        time.sleep(0.01)


@pytest.mark.parametrize("moment", ["starting", "simulating"])
def test_sigterm_ends_a_run_as_an_interrupt_and_leaves_the_old_folder(tmp_path, moment):
    """SIGTERM as soon as the command has its handler (still importing), or once it has
    imported Drake (simulating): exit 130, one line, the old folder as it was."""
    out = tmp_path / "out"
    assert simulate(out, 0.1).wait(timeout=120) == 0
    process = simulate(out, 20.0)
    wait_for(lambda: handles(process.pid, signal.SIGTERM) or process.poll() is not None)
    if moment == "simulating":
        wait_for(lambda: loaded(process.pid, "pydrake") or process.poll() is not None)
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=60) == 130
    err = process.stderr.read().decode()
    assert "interrupted" in err and err.count("\n") == 1 and "Traceback" not in err, err
    assert consistent(out) == pytest.approx(0.1)
    assert [name for name in os.listdir(tmp_path) if name.startswith(".out.")] == []


def _workers(pid: int) -> list[int]:
    """The Dask worker processes a command started (multiprocessing's spawned children)."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                parent = int(f.read().rsplit(")", 1)[1].split()[1])
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmdline = f.read()
        except OSError:
            continue
        if parent == pid and b"spawn_main" in cmdline:
            found.append(int(entry))
    return found


def test_a_sweep_whose_workers_are_killed_keeps_every_row(tmp_path):
    require("dask.distributed")
    config = tmp_path / "s.sweep.yaml"
    config.write_text("base: paper-experiment\ncontrollers: [pid-antiwindup]\nduration_s: 6.0\n"
                      "steady_state_from_s: 3.0\nsamples: 10\nseed: 1\nparameters:\n"
                      "  - {path: 'initial_position_deg[0]', uniform: [300, 420]}\n")
    out = tmp_path / "sweep"
    process = subprocess.Popen([*COMMAND, "sweep", "--config", str(config), "--out", str(out),
                                "--workers", "2", "--quiet"], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE)
    # Ready: both workers run tasks (a worker imports the package, and Drake, with its
    # first task: the cluster has started).
    wait_for(lambda: sum(loaded(w, "pydrake") for w in _workers(process.pid)) >= 2
             or process.poll() is not None, timeout=300)
    kills = 0
    for _ in range(12):
        workers = _workers(process.pid)
        if process.poll() is not None:
            break
        if workers:
            os.kill(workers[kills % len(workers)], signal.SIGKILL)
            kills += 1
        time.sleep(1.0)
    code = process.wait(timeout=600)
    err = process.stderr.read().decode()
    assert kills >= 3 and code in (0, 1), err
    from satrise_drake.outputs.study import read_table

    rows = read_table(next(out.glob("runs.*")))
    assert sorted(r["run"] for r in rows) == list(range(10))  # every run has its row
    assert all(r["status"] == "ok" or r["message"] for r in rows)
    assert (out / "sweep.md").exists()
