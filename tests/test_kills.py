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


def phase(parent, pid: int, name: str = "out") -> str | None:
    """What the writer ``pid`` of ``name`` is doing, from what ``parent`` holds:
    ``"writing"`` (its staging folder, no marker in it yet), ``"placing"`` (the staging folder
    marked: synced, about to trade places), or None (no staging folder of it)."""
    try:
        entries = os.listdir(parent)
    except OSError:
        return None
    for entry in entries:
        if entry.startswith(f".{name}.{pid}.staging."):
            marked = os.path.exists(os.path.join(parent, entry, MARKER))
            return "placing" if marked else "writing"
    return None


def test_kills_aimed_at_every_step_of_the_replacement_leave_the_old_or_the_new(tmp_path):
    """30 kills (SIGKILL, SIGTERM, SIGINT in turn), each aimed at a step the writer is seen
    in (writing its staging folder, or placing it: marked and synced), and the rest at the
    command's end: at every one the folder is a whole old or new run; an interrupt is exit
    130 (before the folder was placed) or 0 (after: it is whole); the next write tidies up."""
    out = tmp_path / "out"
    assert simulate(out, 0.1).wait(timeout=120) == 0
    signals = (signal.SIGKILL, signal.SIGTERM, signal.SIGINT)
    aims = ("writing", "placing", None)
    seen, hits = set(), {aim: 0 for aim in aims}
    for k in range(30):
        duration = 0.1 if k % 2 else 0.3
        signum, aim = signals[k % 3], aims[(k // 3) % 3]
        process = simulate(out, duration)
        done, pid = process.poll, process.pid
        if aim is None:  # at the end: just after the staging folder goes
            wait_for(lambda done=done, pid=pid: phase(tmp_path, pid) or done() is not None)
            wait_for(lambda done=done, pid=pid: not phase(tmp_path, pid) or done() is not None)
        else:
            wait_for(lambda aim=aim, done=done, pid=pid: phase(tmp_path, pid) == aim
                     or done() is not None)
        observed = phase(tmp_path, pid)
        process.send_signal(signum)
        code = process.wait(timeout=60)
        if observed == aim:
            hits[aim] += 1
        seen.add(round(consistent(out), 3))
        if signum == signal.SIGKILL:
            assert code in (-signal.SIGKILL, 0), code
        elif aim is None:  # the command done, its interpreter exiting: that too may be hit
            assert code in (130, 0, -signum), (k, code, process.stderr.read().decode())
        else:
            assert code in (130, 0), (k, aim, observed, code, process.stderr.read().decode())
    assert seen <= {0.1, 0.3}
    assert hits["writing"] >= 6 and hits["placing"] + hits["writing"] >= 10, hits
    # The staging folders of the killed processes go with the next write beside them.
    assert simulate(out, 0.1).wait(timeout=120) == 0
    assert consistent(out) == pytest.approx(0.1)
    assert sorted(os.listdir(tmp_path)) == ["out"]


# A writer of a small output folder, stopped by the test at a chosen step: ``kill`` SIGKILLs
# itself just after the exchange (before the old folder is removed); ``term`` sends itself
# SIGTERM there (held: the folder is placed, then the command ends as a success); ``aside``
# uses the scheme without ``exchange`` and SIGKILLs itself between its two renames.
WRITER = """
import os, signal, sys
import satrise_drake.outputs.files as files
mode, out, label = sys.argv[1], sys.argv[2], sys.argv[3]
parent = os.path.dirname(out)
real_fsync, real_rename = files._fsync_dir, os.rename
def fsync(folder):
    real_fsync(folder)
    if folder == parent and mode in ("kill", "term"):
        os.kill(os.getpid(), signal.SIGKILL if mode == "kill" else signal.SIGTERM)
def rename(a, b):
    real_rename(a, b)
    if mode == "aside" and a == out:
        os.kill(os.getpid(), signal.SIGKILL)
files._fsync_dir = fsync
if mode == "aside":
    files.exchange = lambda a, b: False
    files.os.rename = rename
signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
try:
    with files.atomic_output_dir(out) as staging:
        for name in ("summary.json", "log.txt"):
            with open(os.path.join(staging, name), "w") as f:
                f.write(label)
except files.WrittenThenInterrupted:
    sys.exit(0)
"""


def writer(mode: str, out, label: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", WRITER, mode, str(out), label],
                          check=False, capture_output=True, text=True, timeout=120)


def folder_label(out) -> str:
    assert sorted(os.listdir(out)) == [MARKER, "log.txt", "summary.json"]
    labels = {(out / name).read_text() for name in ("log.txt", "summary.json")}
    assert len(labels) == 1
    return labels.pop()


def test_a_kill_between_the_exchange_and_the_removal_of_the_old_folder(tmp_path):
    out = tmp_path / "out"
    assert writer("none", out, "old").returncode == 0
    result = writer("kill", out, "new")
    assert result.returncode == -signal.SIGKILL
    assert folder_label(out) == "new"  # placed whole, in one step
    left = [name for name in os.listdir(tmp_path) if name != "out" and not name.endswith(".lock")]
    assert len(left) == 1 and ".staging." in left[0]  # the old folder, at the staging name
    assert folder_label(tmp_path / left[0]) == "old"
    assert writer("none", out, "next").returncode == 0  # the next write removes it
    assert folder_label(out) == "next" and sorted(os.listdir(tmp_path)) == ["out"]


def test_an_interrupt_once_the_folder_is_placed_is_a_success(tmp_path):
    out = tmp_path / "out"
    assert writer("none", out, "old").returncode == 0
    result = writer("term", out, "new")
    assert result.returncode == 0, result.stderr
    assert folder_label(out) == "new" and sorted(os.listdir(tmp_path)) == ["out"]


def test_the_scheme_without_exchange_puts_a_set_aside_folder_back(tmp_path):
    """Killed between its two renames, the scheme for systems without ``renameat2`` leaves
    the old folder aside and none in place; the next write beside it puts it back first."""
    out = tmp_path / "out"
    assert writer("none", out, "old").returncode == 0
    assert writer("aside", out, "new").returncode == -signal.SIGKILL
    assert not out.exists()
    aside = [name for name in os.listdir(tmp_path) if ".old." in name]
    assert len(aside) == 1 and folder_label(tmp_path / aside[0]) == "old"
    from satrise_drake.outputs.files import remove_stale_staging

    remove_stale_staging(str(tmp_path), "out")  # what the next write does first
    assert folder_label(out) == "old"
    assert writer("none", out, "next").returncode == 0
    assert folder_label(out) == "next" and sorted(os.listdir(tmp_path)) == ["out"]


def test_the_scheme_without_exchange_undoes_its_first_rename_when_the_second_fails(tmp_path,
                                                                                   monkeypatch):
    from satrise_drake.outputs import files

    out = tmp_path / "out"
    with files.atomic_output_dir(str(out)) as staging:
        (tmp_path / staging / "summary.json").write_text("old")
    real = os.rename

    def failing(a, b):
        if b == str(out) and ".staging." in a:  # the second rename: the new folder in
            raise OSError(28, "No space left on device")
        return real(a, b)

    monkeypatch.setattr(files, "exchange", lambda a, b: False)
    monkeypatch.setattr(files.os, "rename", failing)
    with pytest.raises(ValueError, match="No space left on device"), \
            files.atomic_output_dir(str(out)) as staging:
        (tmp_path / staging / "summary.json").write_text("new")
    monkeypatch.undo()
    assert (out / "summary.json").read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["out"]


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
