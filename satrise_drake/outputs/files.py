"""Writing outputs so that nothing is lost: a user's files are never touched, a folder is
replaced whole and atomically, and every path is tried before any work.

- **Whose folder.** Every output folder holds the package's marker, ``.satrise-drake``
  (``MARKER``), naming the files the package wrote there. An existing folder is replaced only
  when it is empty, or holds the marker and nothing the marker does not name; anything else
  is refused with one line before the run, and left as it is, byte for byte.
- **Atomic at every instant.** ``atomic_output_dir`` yields a staging folder beside the
  target; when the block ends without error the files are synced and the staging folder and
  the target trade places in one ``renameat2(RENAME_EXCHANGE)`` (Linux; the old folder is then
  at the staging name and removed), so a reader sees the old folder or the new, whole, at
  every instant. Where the call is missing (another system, a file system without it) the
  old folder is renamed aside and the new one renamed in, the first rename undone if the
  second fails; a process killed between the two leaves the old folder aside, and the next
  write beside it puts it back. SIGINT and SIGTERM are held over the swap and the removal of
  the old folder, so neither is left half done; an interrupt that arrives there is a success
  (``WrittenThenInterrupted``: the folder is complete).
- **Tried first.** ``check_output_path`` and ``check_output_file`` resolve symbolic links,
  refuse what cannot be the target (a file where a folder goes, a folder that is not ours),
  and create and remove a probe beside the target, named as long as the staging name will
  be, so ``/proc``, ``/sys``, read-only places and names too long fail in the first second.
- **One writer.** While a process writes a folder it holds a lock beside it
  (``.NAME.satrise-drake.lock`` in the parent folder: every writer sees it whatever its
  environment), opened without following symbolic links and refused unless owned by this
  user; a second writer is refused with one line. The lock file goes with the lock.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import dataclasses
import errno
import fcntl
import json
import math
import os
import re
import shutil
import signal
import tempfile
import threading
from contextlib import contextmanager

import numpy as np

# The marker of an output folder: the files the package wrote there (JSON).
MARKER = ".satrise-drake"
# The staging and set-aside folders of a target NAME: .NAME.PID.staging.X, .NAME.PID.old.X.
_STAGING = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.(?P<kind>staging|old)\.[^.]+$")
_LOCK_SUFFIX = ".satrise-drake.lock"
# Locks this process holds: folder -> open lock file (flock is per open file).
_HELD: dict[str, int] = {}
# The longest suffix mkdtemp adds to a prefix (its random part), for the probe's name.
_RANDOM = "x" * 8


class WrittenThenInterrupted(KeyboardInterrupt):
    """An interrupt that arrived once the output was in place: the folder ``path`` is whole
    (the command succeeded; it stopped after)."""

    def __init__(self, path: str):
        super().__init__(path)
        self.path = path


# ----- checks before any work -------------------------------------------------------------


def shown(path: str, limit: int = 100) -> str:
    """``path`` quoted for a message, its middle elided when long (a message is a line)."""
    text = repr(path)
    return text if len(text) <= limit else f"{text[:limit // 2]}...{text[-limit // 3:]}"


def resolved(path: str, what: str) -> str:
    """``path`` absolute with its symbolic links resolved (the real place written)."""
    if not isinstance(path, str) or not path.strip():
        raise ValueError(f"{what} must be a path; got {shown(path)}")
    if "\0" in path:
        raise ValueError(f"{what} must be a path; got a name with a NUL byte")
    return os.path.realpath(os.path.abspath(path))


def check_output_path(path: str, what: str = "output folder") -> str:
    """The real place of the output folder ``path``, refused up front (before any work): a
    path that is not a folder, an existing folder that is not the package's (see the module
    docstring), or a place where the staging folder cannot be created.

    Raises:
        ValueError: one line naming the path and the problem.
    """
    target = resolved(path, what)
    if os.path.lexists(target) and not os.path.isdir(target):
        raise ValueError(f"{what} {shown(target)} exists and is not a folder")
    if os.path.isdir(target):
        foreign = foreign_files(target)
        if foreign:
            raise ValueError(f"{what} {shown(target)} {foreign}; give a new or an empty folder")
    _probe(target, what, ".staging.")
    return target


def check_output_file(path: str, what: str = "output file", *,
                      inside: str | None = None) -> str:
    """The real place of the output file ``path``, refused up front when it is empty, a
    folder, the output folder ``inside`` itself, or in a place where it cannot be created
    (``inside``: an output folder the command writes first, whose own check covers a file
    in it).

    Raises:
        ValueError: one line naming the path and the problem.
    """
    target = resolved(path, what)
    if os.path.isdir(target) or path.endswith(os.sep):
        raise ValueError(f"{what} {shown(target)} is a folder; give a file name")
    if inside is not None and target == resolved(inside, "output folder"):
        raise ValueError(f"{what} {shown(target)} is the output folder; give a file in it or "
                         "beside it")
    if inside is not None and resolved(inside, "output folder") in _ancestors(target):
        return target
    _probe(target, what, ".staging.")
    return target


def check_replaceable_file(path: str, what: str, ours) -> str:
    """``check_output_file``, and where ``path`` exists: refused unless it is a regular file
    that ``ours(path)`` recognises as one satrise-drake wrote (a FIFO, a device or a user's
    file is never opened for writing).

    Raises:
        ValueError: one line naming the path and the problem.
    """
    target = check_output_file(path, what)
    if os.path.lexists(target):
        if not os.path.isfile(target) or os.path.islink(target):
            raise ValueError(f"{what} {shown(target)} exists and is not a regular file (a FIFO, "
                             "a device or a link); give a new name")
        if not ours(target):
            raise ValueError(f"{what} {shown(target)} exists and satrise-drake did not write "
                             "it; give a new name or remove it")
    return target


def place_file(source: str, path: str) -> int:
    """Puts the finished file ``source`` (any folder) at ``path`` at once (``atomic_file``:
    a reader sees the old file or the new); returns its size in bytes."""
    with atomic_file(path) as tmp:
        shutil.copyfile(source, tmp)
    return os.path.getsize(resolved(path, "output file"))


def foreign_files(folder: str) -> str:
    """Why ``folder`` is not the package's to replace, as a clause (``"holds ..."``), or
    ``""`` when it is: empty, or holding the marker and nothing the marker does not name."""
    try:
        names = set(os.listdir(folder))
    except OSError as error:
        raise ValueError(f"cannot read folder {shown(folder)}: {error.strerror}") from None
    names = {name for name in names if not _STAGING.match(name)}
    if not names:
        return ""
    written = marker_files(folder)
    if written is None:
        return (f"holds {len(names)} entries that satrise-drake did not write (it has no "
                f"marker {MARKER})")
    extra = sorted(names - written - {MARKER})
    if not extra:
        return ""
    others = f" and {len(extra) - 1} other entries" if len(extra) > 1 else ""
    return f"holds {extra[0]!r}{others}, which satrise-drake did not write"


def marker_files(folder: str) -> set[str] | None:
    """The names the marker of ``folder`` lists, or None without a readable marker (a file
    of this user, not a link)."""
    path = os.path.join(folder, MARKER)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
    except OSError:
        return None
    try:
        with os.fdopen(fd, encoding="utf-8") as f:
            if os.fstat(f.fileno()).st_size > 1_000_000:
                return None
            data = json.load(f)
        files = data.get("files") if isinstance(data, dict) else None
        if not isinstance(files, list) or not all(isinstance(name, str) for name in files):
            return None
        return set(files)
    except (OSError, ValueError, UnicodeDecodeError):
        return None


def _ancestors(path: str):
    while True:
        parent = os.path.dirname(path)
        if parent == path:
            return
        yield parent
        path = parent


def _nearest_existing(path: str) -> str:
    ancestor = os.path.dirname(path)
    while not os.path.lexists(ancestor):
        ancestor = os.path.dirname(ancestor)
    return ancestor


def _probe(target: str, what: str, kind: str) -> None:
    """Creates and removes, beside ``target`` (or in its nearest existing ancestor, for a
    target whose folders do not exist yet), a folder named as long as the staging folder
    will be: what the write will need, tried now."""
    parent, name = os.path.dirname(target), os.path.basename(target)
    if not name:
        raise ValueError(f"cannot write {what} {shown(target)}: not a name")
    ancestor = parent if os.path.isdir(parent) else _nearest_existing(target)
    if not os.path.isdir(ancestor):
        raise ValueError(f"cannot write {what} {shown(target)}: {shown(ancestor)} is not a folder")
    missing = os.path.relpath(parent, ancestor).split(os.sep) if ancestor != parent else []
    for part in [*missing, name]:
        if len(os.fsencode(part)) + len(f"..{os.getpid()}{kind}") + len(_RANDOM) > 255:
            raise ValueError(f"cannot write {what} {shown(target)}: the name {part[:40]!r}... is "
                             "too long for the file system (its staging name would be above "
                             "255 bytes)")
    stem = missing[0] if missing else name
    try:
        probe = tempfile.mkdtemp(prefix=f".{stem}.{os.getpid()}{kind}", dir=ancestor)
        os.rmdir(probe)
    except OSError as error:
        raise ValueError(f"cannot write {what} {shown(target)}: {error.strerror} (in "
                         f"{shown(ancestor)})") from None


# ----- the lock ---------------------------------------------------------------------------


def _lock_path(out_dir: str) -> str:
    parent, name = os.path.split(out_dir)
    return os.path.join(parent, f".{name}{_LOCK_SUFFIX}")


@contextmanager
def output_lock(out_dir: str):
    """Holds an exclusive lock on ``out_dir`` for the block (a file beside it, see the
    module docstring); a second writer, in any process of any environment, is refused.
    Re-entrant within one process. Creates ``out_dir``'s parent folders if missing.

    Raises:
        ValueError: another process writes this folder now, or the lock cannot be taken.
    """
    out_dir = resolved(out_dir, "output folder")
    if out_dir in _HELD:
        yield
        return
    path = _lock_path(out_dir)
    try:
        os.makedirs(os.path.dirname(out_dir), exist_ok=True)
    except OSError as error:
        raise ValueError(f"cannot write output folder {shown(out_dir)}: {error.strerror}") from None
    fd = _acquire(path, out_dir)
    _HELD[out_dir] = fd
    try:
        yield
    finally:
        del _HELD[out_dir]
        with contextlib.suppress(OSError):
            os.unlink(path)  # while still held: a later writer makes a new one
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def _acquire(path: str, out_dir: str) -> int:
    for _ in range(10):
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
        except OSError as error:
            if error.errno == errno.ELOOP:
                raise ValueError(f"cannot lock output folder {shown(out_dir)}: its lock {shown(path)} "
                                 "is a symbolic link (not followed)") from None
            raise ValueError(f"cannot lock output folder {shown(out_dir)}: {error.strerror}") from None
        status = os.fstat(fd)
        if status.st_uid != os.geteuid():
            os.close(fd)
            raise ValueError(f"cannot lock output folder {shown(out_dir)}: its lock {shown(path)} "
                             "belongs to another user")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as error:
            os.close(fd)
            if error.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise ValueError(f"output folder {shown(out_dir)} is being written by another "
                                 "process; wait for it or choose another folder") from None
            raise ValueError(f"cannot lock output folder {shown(out_dir)}: {error.strerror}") from None
        try:
            current = os.stat(path, follow_symlinks=False)
        except OSError:
            current = None
        if current is not None and (current.st_ino, current.st_dev) == (status.st_ino,
                                                                        status.st_dev):
            return fd
        os.close(fd)  # the file was removed by the writer before: take the new one
    raise ValueError(f"cannot lock output folder {shown(out_dir)}: its lock keeps changing")


# ----- the swap ---------------------------------------------------------------------------


def _renameat2():
    """glibc's ``renameat2``, or None where it is missing."""
    libc_name = ctypes.util.find_library("c")
    if not libc_name:
        return None
    try:
        function = ctypes.CDLL(libc_name, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                         ctypes.c_uint]
    function.restype = ctypes.c_int
    return function


_RENAMEAT2 = _renameat2()
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def exchange(a: str, b: str) -> bool:
    """Swaps the paths ``a`` and ``b`` in one step; False where the system cannot (then
    nothing changed).

    Raises:
        OSError: the call failed for another reason.
    """
    if _RENAMEAT2 is None:
        return False
    if _RENAMEAT2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), b)


def _replace_aside(staging: str, out_dir: str) -> str:
    """The scheme where ``exchange`` is missing: the old folder renamed aside, the new one
    renamed in, the first rename undone if the second fails; returns the old folder's
    place."""
    parent, name = os.path.split(out_dir)
    old = tempfile.mkdtemp(prefix=f".{name}.{os.getpid()}.old.", dir=parent)
    os.rename(out_dir, old)  # (an empty folder of a unique name, which the rename replaces)
    try:
        os.rename(staging, out_dir)
    except OSError:
        os.rename(old, out_dir)  # the rollback: the old folder back in place
        raise
    return old


@contextmanager
def _signals_held():
    """SIGINT and SIGTERM held back over the block (the main thread only); delivered after."""
    held = {signal.SIGINT, signal.SIGTERM}
    main = threading.current_thread() is threading.main_thread()
    if main:
        signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        if main:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, held)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_staging(parent: str, name: str) -> None:
    """Tidies what a killed writer of ``name`` left in ``parent``: its staging folders are
    removed; a folder it had set aside is put back where ``name`` is missing (the scheme
    without ``exchange``, killed between its two renames), else removed."""
    try:
        entries = sorted(os.listdir(parent))
    except OSError:
        return
    target = os.path.join(parent, name)
    for entry in entries:
        match = _STAGING.match(entry)
        if not match or match["name"] != name or _alive(int(match["pid"])):
            continue
        path = os.path.join(parent, entry)
        if match["kind"] == "old" and not os.path.lexists(target):
            with contextlib.suppress(OSError):
                os.rename(path, target)
                continue
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                os.remove(path)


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
    staging folder, marked and synced, replaces ``out_dir`` whole (see the module
    docstring). ``final_file`` must be among what the block wrote (what readers look for).

    Raises:
        ValueError: ``out_dir`` is refused (``check_output_path``), locked by another
            process, changed by someone else meanwhile, or cannot be written; nothing is then
            changed.
        WrittenThenInterrupted: an interrupt arrived while the folder was put in place; it
            is in place, whole.
    """
    out_dir = check_output_path(out_dir)
    parent, name = os.path.dirname(out_dir), os.path.basename(out_dir)
    with output_lock(out_dir):
        remove_stale_staging(parent, name)
        try:
            staging = tempfile.mkdtemp(prefix=f".{name}.{os.getpid()}.staging.", dir=parent)
        except OSError as error:
            raise ValueError(f"cannot write output folder {shown(out_dir)}: {error.strerror}") from None
        try:
            yield staging
            written = [entry for entry in os.listdir(staging) if entry != MARKER]
            if final_file not in written:
                raise RuntimeError(f"the output's result file {final_file} was not written")
            _write_marker(os.path.join(staging, MARKER), written)
            os.chmod(staging, 0o777 & ~_umask())
            _fsync_tree(staging)
            changed = os.path.isdir(out_dir) and foreign_files(out_dir)
            if changed:
                raise ValueError(f"output folder {shown(out_dir)} {changed} (it changed while the "
                                 "command ran); left as it is")
            placed = False
            try:
                with _signals_held():
                    if not os.path.lexists(out_dir):
                        os.rename(staging, out_dir)
                    elif not exchange(staging, out_dir):
                        old = _replace_aside(staging, out_dir)
                        shutil.rmtree(old, ignore_errors=True)
                    placed = True  # (after an exchange the old folder is at the staging name)
                    _fsync_dir(parent)
                    shutil.rmtree(staging, ignore_errors=True)
            except KeyboardInterrupt:
                if not placed:
                    raise
                raise WrittenThenInterrupted(out_dir) from None  # held until in place
        except OSError as error:
            raise ValueError(f"cannot write output folder {shown(out_dir)}: {error.strerror}") from None
        finally:
            shutil.rmtree(staging, ignore_errors=True)


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


@contextmanager
def atomic_file(path: str, *, shared: bool = True):
    """Yields a temporary path beside ``path``; when the block ends without error the file
    written there is synced and renamed over ``path`` (its folder synced after), so a reader
    sees the old file or the new, never part of one. ``shared``: the permissions a new file
    gets from the umask (else 0600). On error nothing is left behind. A file written into an
    output folder of the package is added to its marker.

    Raises:
        ValueError: ``path`` cannot be written.
    """
    path = resolved(path, "output file")
    folder, name = os.path.split(path)
    try:
        os.makedirs(folder, exist_ok=True)
        if os.path.isdir(path):
            raise IsADirectoryError(errno.EISDIR, "is a folder")
        remove_stale_staging(folder, name)
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.{os.getpid()}.staging.", dir=folder)
        os.close(fd)
    except OSError as error:
        raise ValueError(f"cannot write {shown(path)}: {error.strerror}") from None
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        if shared:
            os.chmod(tmp, 0o666 & ~_umask())
        written = marker_files(folder)
        if written is not None and name not in written:
            marker = os.path.join(folder, f"{MARKER}.{os.getpid()}.staging")
            _write_marker(marker, written | {name})
            os.replace(marker, os.path.join(folder, MARKER))
        os.replace(tmp, path)
        _fsync_dir(folder)
    except OSError as error:
        raise ValueError(f"cannot write {shown(path)}: {error.strerror}") from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _write_marker(path: str, names) -> None:
    """The marker at ``path``: the package wrote ``names`` (synced)."""
    with open(path, "w", encoding="utf-8") as f:
        json.dump({"written_by": "satrise-drake", "files": sorted(names)}, f, indent=1)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())


def atomic_write_text(path: str, text: str, *, shared: bool = True) -> int:
    """Writes ``text`` to ``path`` at once (``atomic_file``); returns its size in bytes."""
    with atomic_file(path, shared=shared) as tmp, open(tmp, "w") as f:
        f.write(text)
    return os.path.getsize(resolved(path, "output file"))


def plain_data(value):
    """Dataclasses, arrays and numpy numbers as plain data for JSON; a non-finite float as
    None (null)."""
    if dataclasses.is_dataclass(value):
        return {f.name: plain_data(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): plain_data(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain_data(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_json(path: str, data: dict) -> None:
    with open(path, "w") as f:
        json.dump(data, f, indent=2, allow_nan=True)
        f.write("\n")


def write_npz(path: str, arrays: dict[str, np.ndarray]) -> None:
    np.savez_compressed(path, **arrays)
