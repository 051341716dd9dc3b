"""The edges, class by class (issue 21): a user's files are never touched, output paths are
tried before any work, effort is bounded, nonsense and bad API arguments are refused with one
line naming the field, the studies' failures are one line, and the lock is beside the output.

Each case through the command line or the API, within seconds: exit 2 (1 for a failed study,
130 for an interrupt), one line naming the cause, no traceback, nothing of the user's changed
byte for byte, nothing left behind. (Kills aimed at the swap: test_kills.py.)"""

import hashlib
import os
import pathlib
import signal
import socket
import subprocess
import sys
import threading

import pytest
from helpers import forbid_work, require, run_cli

from satrise_drake.outputs import files

QUICK = ["--duration", "0.2", "--steady-from", "0.1", "--quiet"]
COMMAND = [sys.executable, "-m", "satrise_drake.cli"]


def tree(folder) -> dict:
    """Every file under ``folder`` (hidden ones too) and its digest: what must not change."""
    out = {}
    for root, dirs, names in os.walk(folder):
        for name in dirs + names:
            path = os.path.join(root, name)
            key = os.path.relpath(path, folder)
            out[key] = (hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()
                        if os.path.isfile(path) else "dir")
    return out


def refused(capsys, args, message, *, around=None, code=2):
    """Runs the command; checks the refusal (one line naming ``message``) and that ``around``
    (a folder) is byte for byte as before, nothing added. With ``forbid_work`` in force, a
    refusal that came after the run started fails the test."""
    before = tree(around) if around is not None else None
    result = run_cli(args)
    err = capsys.readouterr().err
    assert result == code, err
    assert message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err and len(err) < 400, err
    if before is not None:
        assert tree(around) == before
    return err


@pytest.fixture
def before_work(monkeypatch):
    """The refusals of this test come before any run or cluster (``forbid_work``)."""
    forbid_work(monkeypatch)


# ----- 1. a user's files -------------------------------------------------------------------


def test_a_folder_with_a_file_of_the_user_is_never_replaced(tmp_path, capsys, before_work):
    folder = tmp_path / "p"
    folder.mkdir()
    (folder / "summary.json").write_text("{}")
    (folder / "thesis.tex").write_text("x")
    refused(capsys, ["simulate", "--out", str(folder), "--duration", "30"],
            "that satrise-drake did not write (it has no marker", around=tmp_path)
    # A stand-in home folder: a result file's name does not make it an output.
    home = tmp_path / "home"
    (home / ".ssh").mkdir(parents=True)
    (home / ".ssh" / "id").write_text("key")
    (home / ".bashrc").write_text("alias")
    (home / "summary.json").write_text("{}")
    refused(capsys, ["compare", "--out", str(home), "--duration", "30"], "did not write",
            around=tmp_path)


def test_an_output_with_a_file_of_the_user_added_is_refused_naming_it(tmp_path, capsys):
    out = tmp_path / "out"
    assert run_cli(["simulate", "--out", str(out), *QUICK]) == 0
    (out / "notes.txt").write_text("mine")
    refused(capsys, ["simulate", "--out", str(out), *QUICK],
            "holds 'notes.txt', which satrise-drake did not write", around=tmp_path)
    (out / "notes.txt").unlink()
    assert run_cli(["simulate", "--out", str(out), *QUICK]) == 0  # its own output: replaced
    assert files.marker_files(str(out)) == {"log.npz", "summary.json", "torque.png",
                                            "tracking_error.png"}


def test_a_marker_does_not_vouch_for_what_it_does_not_name(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / files.MARKER).write_text('{"files": ["summary.json"]}')
    (out / "summary.json").write_text("{}")
    assert files.foreign_files(str(out)) == ""
    (out / "data.csv").write_text("1")
    assert "holds 'data.csv'" in files.foreign_files(str(out))
    (out / files.MARKER).write_text("not json")
    assert "no marker" in files.foreign_files(str(out))
    os.remove(out / files.MARKER)
    os.symlink(tmp_path / "elsewhere.json", out / files.MARKER)  # a link is not followed
    (tmp_path / "elsewhere.json").write_text('{"files": ["summary.json", "data.csv"]}')
    assert "no marker" in files.foreign_files(str(out))


# ----- 3. output paths tried first ---------------------------------------------------------


@pytest.mark.parametrize("target, message", [
    ("/proc/x", "cannot write output folder '/proc/x'"),
    ("/sys/x", "cannot write output folder '/sys/x'"),
    ("LONG", "is too long for the file system"),
])
def test_an_output_folder_that_cannot_be_written_fails_at_once(tmp_path, capsys, before_work,
                                                               target, message):
    target = str(tmp_path / ("a" * 300)) if target == "LONG" else target
    refused(capsys, ["simulate", "--out", target, "--duration", "30", "--quiet"], message,
            around=tmp_path)


def test_html_paths_are_tried_before_the_run(tmp_path, capsys, before_work):
    out = tmp_path / "out"
    refused(capsys, ["simulate", "--out", str(out), "--html", "/proc/x.html", "--duration",
                     "30", "--quiet"], "cannot write HTML file '/proc/x.html'", around=tmp_path)
    refused(capsys, ["simulate", "--out", str(out), "--html", str(out), "--duration", "30",
                     "--quiet"], "is the output folder", around=tmp_path)


def test_a_symlinked_output_folder_is_written_where_it_points(tmp_path, capsys):
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    for _ in range(2):  # the second replaces the first
        assert run_cli(["simulate", "--out", str(link), *QUICK]) == 0, capsys.readouterr().err
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert (real / "summary.json").exists()
    assert sorted(os.listdir(tmp_path)) == ["link", "real"]  # no staging or set-aside left


# ----- 4. effort -------------------------------------------------------------------------


def test_a_pace_slower_than_the_limit_is_refused(tmp_path, capsys, before_work):
    scenario = tmp_path / "s.yaml"
    scenario.write_text("simulation:\n  simulator:\n    target_realtime_rate: 1.0e-6\n")
    refused(capsys, ["simulate", "--scenario", str(scenario), "--out", str(tmp_path / "out"),
                     *QUICK], "paces the 30 s run to 30,000,000 s of wall time, above the "
                              "limit of 3600 s")


@pytest.mark.slow
def test_a_paced_run_hears_sigterm_while_drake_sleeps(tmp_path):
    """Paced to 200 s of wall time for 0.2 s simulated: SIGTERM once the run is under way
    ends it (exit 130) long before the pace would."""
    from test_kills import loaded, wait_for

    scenario = tmp_path / "s.yaml"
    scenario.write_text("simulation:\n  simulator:\n    target_realtime_rate: 0.001\n")
    process = subprocess.Popen([*COMMAND, "simulate", "--scenario", str(scenario), "--out",
                                str(tmp_path / "out"), *QUICK], stderr=subprocess.PIPE)
    wait_for(lambda: loaded(process.pid, "pydrake") or process.poll() is not None)
    process.send_signal(signal.SIGTERM)  # (building or pacing: either way, 130)
    assert process.wait(timeout=60) == 130
    assert "interrupted" in process.stderr.read().decode()
    assert not (tmp_path / "out").exists()


def test_a_screenshot_of_a_billion_seconds_is_refused(tmp_path, capsys, before_work):
    page = tmp_path / "a.html"
    page.write_text("<html></html>")
    refused(capsys, ["screenshot", str(page), "--at", "1e9", "--out", str(tmp_path / "a.png")],
            "within 0 to 3600 s of animation")


# ----- 5. nonsense -------------------------------------------------------------------------


@pytest.mark.parametrize("text, message", [
    ("simulation:\n  log_period_s: 1000\n", "leaves 0 log samples in the steady state"),
    ("initial_position_deg: [1.0e300, 0.0]\n", "'initial_position_deg' must be within +-1e+06"),
    ("initial_velocity_deg_s: [0.0, 1.0e12]\n", "'initial_velocity_deg_s' must be within"),
    ("payload: {mass_kg: 1.0, link: world}\n",
     "'payload.link' must be a link of the model that moves (link1, link2); got 'world'"),
])
def test_nonsense_in_a_scenario_is_refused(tmp_path, capsys, before_work, text, message):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(text)
    refused(capsys, ["simulate", "--scenario", str(scenario), "--out", str(tmp_path / "out"),
                     "--duration", "30", "--quiet"], message, around=tmp_path)


@pytest.mark.parametrize("args, message", [
    (["--inertias", "1e308", "1", "--masses", "1", "1", "--lengths", "1", "1", "--com", "0.1",
      "0.1"], "'I1' must be at most 1e+06"),
    (["--p", "1e300", "1e300", "1e299"], "'p1' must be at most 1e+06"),
    (["--lengths", "1e200", "1", "--masses", "1", "1", "--com", "0.1", "0.1", "--inertias", "1",
      "1"], "'l1' must be at most 100"),
])
def test_an_arm_beyond_physics_is_refused(tmp_path, capsys, args, message):
    refused(capsys, ["urdf", *args, "--out", str(tmp_path / "a.urdf")], message,
            around=tmp_path)


def test_the_api_refuses_what_a_diagram_cannot_take():
    from pydrake.systems.framework import DiagramBuilder

    from satrise_drake import (
        DesiredTrajectory,
        FrictionParams,
        JointFriction,
        SaturatedRiseController,
        SaturatedRiseGains,
        add_tracking_loop,
        load_arm,
    )

    builder = DiagramBuilder()
    plant = load_arm("two_link_arm.urdf", builder)
    law = SaturatedRiseController(SaturatedRiseGains())
    kwargs = {"trajectory": DesiredTrajectory(), "torque_limits": [60.0, 15.0]}
    for changes, message in (
            ({"control_period_s": float("nan")}, "control_period_s must be >= 0"),
            ({"log_period_s": 0.0}, "log_period_s must be positive"),
            ({"friction": JointFriction(FrictionParams.none(), num_joints=3)},
             "friction is sized for 3 joints, the plant has 2")):
        with pytest.raises(ValueError, match=message):
            add_tracking_loop(builder, plant, law, **kwargs, **changes)
    with pytest.raises(ValueError, match="plant must be a finalized MultibodyPlant; got NoneType"):
        add_tracking_loop(builder, None, law, **kwargs)
    with pytest.raises(ValueError, match="controller must be a Drake system .* got str"):
        add_tracking_loop(builder, plant, "saturated-rise", **kwargs)
    with pytest.raises(ValueError, match="control period must be >= 0"):
        SaturatedRiseController(SaturatedRiseGains(), period=float("nan"))


# ----- 6. tracebacks -----------------------------------------------------------------------


def test_a_scheduler_that_is_not_dask_is_one_line(tmp_path, capsys):
    require("dask.distributed")
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(5)

    def answer():
        while True:
            try:
                connection, _ = server.accept()
                connection.sendall(b"\xff" * 64 + b"HTTP/1.1 200 OK\r\n\r\nnot dask")
                connection.close()
            except OSError:
                return

    threading.Thread(target=answer, daemon=True).start()
    config = tmp_path / "s.yaml"
    config.write_text("base: paper-experiment\ncontrollers: [pid-antiwindup]\nduration_s: 0.2\n"
                      "steady_state_from_s: 0.1\n")
    try:
        refused(capsys, ["sweep", "--config", str(config), "--out", str(tmp_path / "out"),
                         "--scheduler", f"tcp://127.0.0.1:{server.getsockname()[1]}",
                         "--quiet"], "cannot use the Dask scheduler", around=tmp_path)
    finally:
        server.close()


def test_a_cluster_that_does_not_start_is_one_line(monkeypatch):
    distributed = require("dask.distributed")
    from satrise_drake.studies.cluster import dask_client

    def failing(*args, **kwargs):
        raise RuntimeError("Nanny failed to start.")

    monkeypatch.setattr(distributed, "LocalCluster", failing)
    refusal = pytest.raises(ValueError, match=r"LocalCluster of 2 workers did not start: "
                                              r"RuntimeError: Nanny failed to start\.")
    with refusal, dask_client(workers=2):
        pass


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupt_while_the_command_imports_is_one_line(tmp_path, signum):
    from test_kills import handles, wait_for

    process = subprocess.Popen([*COMMAND, "simulate", "--out", str(tmp_path / "out"), *QUICK],
                               stderr=subprocess.PIPE)
    wait_for(lambda: handles(process.pid, signal.SIGTERM) or process.poll() is not None)
    process.send_signal(signum)
    assert process.wait(timeout=60) == 130
    err = process.stderr.read().decode()
    assert err.strip() == "satrise-drake: interrupted", err
    assert not (tmp_path / "out").exists()


# ----- 7. a study whose workers cannot be kept alive ---------------------------------------


@pytest.mark.slow
def test_a_study_without_workers_ends_with_failed_rows(tmp_path):
    require("dask.distributed")
    from satrise_drake.assembly import load_scenario
    from satrise_drake.studies.cluster import Task, dask_client, run_tasks

    scenario = load_scenario().with_run_window(20.0, 10.0)
    tasks = [Task(scenario, "pid-antiwindup", {"run": k}) for k in range(3)]
    with dask_client(workers=1) as client:
        client.cluster.scale(0)  # the workers gone, none coming back
        rows = run_tasks(client, tasks, workerless_timeout_s=2.0)
    assert [row["run"] for row in rows] == [0, 1, 2]
    assert all(row["status"] == "failed" and "no Dask worker alive for 2 s" in row["message"]
               for row in rows)


# ----- 8. messages -------------------------------------------------------------------------


def test_a_long_value_is_named_by_its_size_not_echoed(tmp_path, capsys, before_work):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"initial_position_deg: {[0.0] * 50000}\n")
    err = refused(capsys, ["simulate", "--scenario", str(scenario), "--out",
                           str(tmp_path / "out"), *QUICK], "a list of 50000 entries")
    assert "initial_position_deg" in err


def test_a_sweep_seed_below_zero_is_named_before_the_cluster(tmp_path, capsys, before_work):
    config = tmp_path / "s.yaml"
    config.write_text("base: paper-experiment\nseed: -1\n")
    refused(capsys, ["sweep", "--config", str(config), "--out", str(tmp_path / "out"),
                     "--quiet"], "sweep file: 'seed' must be a whole number >= 0; got -1")


def test_a_file_that_is_not_a_scenario_is_named_not_echoed(tmp_path, capsys, before_work):
    secret = tmp_path / "passwd"
    secret.write_text("root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1::/usr/sbin:/bin/sh\n")
    err = refused(capsys, ["simulate", "--scenario", str(secret), "--out",
                           str(tmp_path / "out"), *QUICK], str(secret))
    assert "root" not in err.replace(str(tmp_path), "") and "/bin/bash" not in err


def test_an_interrupted_search_writes_no_gains_file(tmp_path):
    from satrise_drake.assembly import load_scenario
    from satrise_drake.assembly.registry import gain_space
    from satrise_drake.outputs.study import write_tune
    from satrise_drake.studies.tune import TuneResult

    space = gain_space(load_scenario(), "pid-antiwindup")
    trial = {"trial": 0, "value": 1.0, "feasible": True, "message": ""}
    trial.update(dict(zip(space.names, space.start)))
    result = TuneResult(space, space.gains(space.start), 1.0, [trial], missing=5,
                        interrupted="interrupted")
    path = write_tune(result, str(tmp_path / "tune"))
    assert path.name == "tune.md" and not (tmp_path / "tune" / "gains.yaml").exists()
    assert "no `gains.yaml`: the search did not finish" in path.read_text()


# ----- 9. the lock -------------------------------------------------------------------------


def test_the_lock_is_beside_the_output_and_seen_whatever_the_environment(tmp_path, capsys):
    out = tmp_path / "out"
    holder = subprocess.Popen(
        [sys.executable, "-c",
         ("import sys\nfrom satrise_drake.outputs.files import output_lock\n"
          f"with output_lock({str(out)!r}):\n    print('held', flush=True)\n"
          "    sys.stdin.read()\n")],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, env={**os.environ, "TMPDIR": "/var/tmp"})
    try:
        assert holder.stdout.readline().strip() == b"held"
        assert (tmp_path / ".out.satrise-drake.lock").exists()
        refused(capsys, ["simulate", "--out", str(out), *QUICK],
                "is being written by another process")
    finally:
        holder.communicate(b"", timeout=60)
    assert not (tmp_path / ".out.satrise-drake.lock").exists()  # it goes with the lock
    assert run_cli(["simulate", "--out", str(out), *QUICK]) == 0
    assert sorted(os.listdir(tmp_path)) == ["out"]


def test_a_lock_that_is_a_link_or_another_users_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    target = tmp_path / "elsewhere"
    lock = tmp_path / ".out.satrise-drake.lock"
    lock.symlink_to(target)
    refused(capsys, ["simulate", "--out", str(out), *QUICK], "is a symbolic link (not followed)")
    assert not target.exists()  # the link was not followed
    lock.unlink()
    lock.write_text("")
    if os.geteuid() == 0:
        os.chown(lock, 4321, 4321)
        refused(capsys, ["simulate", "--out", str(out), *QUICK], "belongs to another user")
        assert lock.exists() and lock.stat().st_uid == 4321


def test_a_local_cluster_listens_on_loopback_only():
    require("dask.distributed")
    from satrise_drake.studies.cluster import dask_client

    with dask_client(workers=1) as client:
        info = client.scheduler_info()
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        assert all(address.startswith("tcp://127.0.0.1:") for address in info["workers"])
        ports = [int(address.rsplit(":", 1)[1]) for address in
                 [client.scheduler.address, *info["workers"]]]
        ports += list(info.get("services", {}).values())  # the scheduler's HTTP server
        for port in ports:
            assert listening(port) == {"127.0.0.1"}, port


def listening(port: int) -> set[str]:
    """The local addresses that listen on TCP ``port`` (from /proc/net/tcp and tcp6)."""
    found = set()
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        try:
            lines = pathlib.Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state != "0A" or int(hex_port, 16) != port:  # 0A: LISTEN
                continue
            if width == 8:
                found.add(socket.inet_ntoa(bytes.fromhex(address)[::-1]))
            else:
                found.add("::" if int(address, 16) == 0 else address)
    return found


def test_an_error_raised_while_an_interrupt_unwinds_is_the_interrupt(tmp_path, capsys,
                                                                       monkeypatch):
    """An interrupt that lands inside a writer (numpy's savez: zipfile then refuses to close
    with a handle open and raises ValueError) ends the command as interrupted, 130, not as
    a refusal."""
    real = files.np.savez_compressed

    def interrupted_savez(file, **arrays):
        import zipfile

        with zipfile.ZipFile(file, "w") as archive, archive.open("t.npy", "w"):
            raise KeyboardInterrupt  # as SIGINT would, in the middle of the write
        real(file, **arrays)

    monkeypatch.setattr(files.np, "savez_compressed", interrupted_savez)
    out = tmp_path / "out"
    code = run_cli(["simulate", "--duration", "0.05", "--steady-from", "0.02", "--out", str(out),
                    "--quiet"])
    assert code == 130
    assert capsys.readouterr().err.strip().splitlines()[-1] == "satrise-drake: interrupted"
    assert not out.exists()
