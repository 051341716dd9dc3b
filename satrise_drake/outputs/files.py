"""Writing outputs so that nothing is half-done: a folder is replaced whole or not at all.

``atomic_output_dir`` yields a staging folder beside the output folder; when the caller's
block ends without error, every file in it is synced to disk and the staging folder takes
the output folder's place (the old one renamed aside, the new one renamed in, the old one
removed), so a reader sees the old folder or the new one, never a mix. While a process
writes a folder it holds a lock on it (``output_lock``): a second writer of the same folder
is refused with one line. Staging folders left by a killed process are removed by the next
write beside them. ``atomic_write_text`` does the same for a single file.

A folder that exists is replaced only if it is empty or an output of this package (it
holds one of the result files its commands write, ``RESULT_FILES``), so ``--out ~`` cannot
delete a home folder.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import re
import shutil
import tempfile
from contextlib import contextmanager

import numpy as np

# The files that mark a folder as an output of this package (each command writes one).
RESULT_FILES = ("summary.json", "comparison.json", "robustness.json", "sweep.md", "tune.md",
                "gains.yaml", "region.md", "margins.json")
_STAGING = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.(staging|old)\.[^.]+$")
# Locks this process holds: folder -> open lock file (flock is per open file).
_HELD: dict[str, int] = {}


def check_output_path(path: str, what: str = "output folder") -> str:
    """``path`` made absolute, refused up front (before any work) when it is empty, when it
    exists and is not a folder, or when its parent cannot be created or written.

    Raises:
        ValueError: one line naming the path and the problem.
    """
    if not isinstance(path, str) or not path.strip():
        raise ValueError(f"{what} must be a path; got {path!r}")
    absolute = os.path.abspath(path)
    if os.path.exists(absolute) and not os.path.isdir(absolute):
        raise ValueError(f"{what} {absolute!r} exists and is not a folder")
    _check_parent(absolute, what)
    if os.path.isdir(absolute) and not _replaceable(absolute):
        raise ValueError(f"{what} {absolute!r} holds files that satrise-drake did not write; "
                         "give a new or an empty folder")
    return absolute


def check_output_file(path: str, what: str = "output file", *, inside: str | None = None) -> str:
    """``path`` made absolute, refused up front when it is empty, a folder, or in a folder
    that cannot be created or written (``inside``: a folder the command creates first)."""
    if not isinstance(path, str) or not path.strip():
        raise ValueError(f"{what} must be a path; got {path!r}")
    absolute = os.path.abspath(path)
    if os.path.isdir(absolute) or path.endswith(os.sep):
        raise ValueError(f"{what} {absolute!r} is a folder; give a file name")
    parent = os.path.dirname(absolute)
    if inside is not None and os.path.abspath(inside) in (parent, *_parents(parent)):
        return absolute  # in the output folder, which is checked (and made) on its own
    _check_parent(os.path.join(parent, "x"), what)
    return absolute


def _parents(path: str):
    while True:
        parent = os.path.dirname(path)
        if parent == path:
            return
        yield parent
        path = parent


def _check_parent(absolute: str, what: str) -> None:
    """The nearest existing ancestor of ``absolute`` is a folder this process may write."""
    ancestor = os.path.dirname(absolute)
    while not os.path.exists(ancestor):
        ancestor = os.path.dirname(ancestor)
    if not os.path.isdir(ancestor):
        raise ValueError(f"cannot write {what} {absolute!r}: {ancestor!r} is not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write {what} {absolute!r}: {ancestor!r} is not writable")


def _replaceable(folder: str) -> bool:
    names = set(os.listdir(folder))
    return not names or bool(names & set(RESULT_FILES))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_staging(parent: str, name: str) -> None:
    """Removes the staging and set-aside folders of ``name`` in ``parent`` whose process is
    gone (killed while writing)."""
    try:
        entries = os.listdir(parent)
    except OSError:
        return
    for entry in entries:
        match = _STAGING.match(entry)
        if match and match["name"] == name and not _alive(int(match["pid"])):
            path = os.path.join(parent, entry)
            if os.path.isdir(path):
                shutil.rmtree(path, ignore_errors=True)
            else:
                try:
                    os.remove(path)
                except OSError:
                    pass


def _lock_path(out_dir: str) -> str:
    """The lock file of an output folder: in this user's folder of locks under the system's
    temporary folder, so that nothing is left beside the outputs."""
    folder = os.path.join(tempfile.gettempdir(), f"satrise-drake-locks-{os.getuid()}")
    os.makedirs(folder, mode=0o700, exist_ok=True)
    digest = hashlib.sha256(os.path.realpath(out_dir).encode()).hexdigest()[:32]
    return os.path.join(folder, f"{digest}.lock")


@contextmanager
def output_lock(out_dir: str):
    """Holds an exclusive lock on ``out_dir`` for the block; a second writer, in any process
    of this user, is refused. Re-entrant within one process.

    Raises:
        ValueError: another process writes this folder now.
    """
    out_dir = os.path.abspath(out_dir)
    if out_dir in _HELD:
        yield
        return
    try:
        fd = os.open(_lock_path(out_dir), os.O_RDWR | os.O_CREAT, 0o600)
    except OSError as error:
        raise ValueError(f"cannot write output folder {out_dir!r}: {error.strerror}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as error:
        os.close(fd)
        if error.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
            raise ValueError(f"output folder {out_dir!r} is being written by another "
                             "process; wait for it or choose another folder") from None
        raise ValueError(f"cannot lock output folder {out_dir!r}: {error.strerror}") from None
    _HELD[out_dir] = fd
    try:
        yield
    finally:
        del _HELD[out_dir]
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def _fsync_tree(folder: str) -> None:
    for root, _, files in os.walk(folder):
        for name in files:
            fd = os.open(os.path.join(root, name), os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        _fsync_dir(root)


def _fsync_dir(folder: str) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_output_dir(out_dir: str, final_file: str = "summary.json"):
    """Yields a staging folder beside ``out_dir``; when the block ends without error the
    staging folder, synced to disk, replaces ``out_dir`` whole (see the module docstring).
    ``final_file`` must be among what the block wrote (it is what readers look for).

    Raises:
        ValueError: ``out_dir`` is refused (``check_output_path``), locked by another
            process, or cannot be written; nothing is then changed.
    """
    out_dir = check_output_path(out_dir)
    parent, name = os.path.dirname(out_dir), os.path.basename(out_dir)
    with output_lock(out_dir):
        remove_stale_staging(parent, name)
        try:
            os.makedirs(parent, exist_ok=True)
            staging = tempfile.mkdtemp(prefix=f".{name}.{os.getpid()}.staging.", dir=parent)
        except OSError as error:
            raise ValueError(f"cannot write output folder {out_dir!r}: {error.strerror}") from None
        try:
            yield staging
            if final_file not in RESULT_FILES or not os.path.exists(
                    os.path.join(staging, final_file)):
                raise RuntimeError(f"the output's result file {final_file} was not written")
            os.chmod(staging, 0o777 & ~_umask())
            _fsync_tree(staging)
            old = None
            if os.path.isdir(out_dir):
                # An empty folder of a unique name, which the rename replaces.
                old = tempfile.mkdtemp(prefix=f".{name}.{os.getpid()}.old.", dir=parent)
                os.rename(out_dir, old)
            os.rename(staging, out_dir)
            _fsync_dir(parent)
            if old:
                shutil.rmtree(old, ignore_errors=True)
        except OSError as error:
            raise ValueError(f"cannot write output folder {out_dir!r}: {error.strerror}") from None
        finally:
            shutil.rmtree(staging, ignore_errors=True)


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


@contextmanager
def atomic_file(path: str, *, shared: bool = True):
    """Yields a temporary path beside ``path``; when the block ends without error the file
    written there is synced and renamed over ``path``, so a reader sees the old file or the
    new, never part of one. ``shared``: the permissions a new file gets from the umask
    (else 0600). On error nothing is left behind.

    Raises:
        ValueError: ``path`` cannot be written.
    """
    folder = os.path.dirname(os.path.abspath(path))
    name = os.path.basename(path)
    try:
        os.makedirs(folder, exist_ok=True)
        if os.path.isdir(path):
            raise IsADirectoryError(errno.EISDIR, "is a folder")
        remove_stale_staging(folder, name)
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.{os.getpid()}.staging.", dir=folder)
        os.close(fd)
    except OSError as error:
        raise ValueError(f"cannot write {path!r}: {error.strerror}") from None
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        if shared:
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as error:
        raise ValueError(f"cannot write {path!r}: {error.strerror}") from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def atomic_write_text(path: str, text: str, *, shared: bool = True) -> int:
    """Writes ``text`` to ``path`` at once (``atomic_file``); returns its size in bytes."""
    with atomic_file(path, shared=shared) as tmp, open(tmp, "w") as f:
        f.write(text)
    return os.path.getsize(path)


def write_json(path: str, data: dict) -> None:
    with open(path, "w") as f:
        json.dump(data, f, indent=2, allow_nan=True)
        f.write("\n")


def write_npz(path: str, arrays: dict[str, np.ndarray]) -> None:
    np.savez_compressed(path, **arrays)
