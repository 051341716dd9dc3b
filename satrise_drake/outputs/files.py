"""Writing a run's files atomically: all of them appear, or none."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from contextlib import contextmanager

import numpy as np


@contextmanager
def atomic_output_dir(out_dir: str, final_file: str = "summary.json"):
    """Yields a temporary folder beside ``out_dir``; on success moves its files into it.

    Files are moved one by one with ``os.replace`` (atomic per file) and ``final_file``
    last, so a folder holding ``final_file`` holds the complete set. On error nothing is
    moved and the temporary folder is removed.

    Raises:
        ValueError: ``out_dir`` cannot be created or written.
    """
    out_dir = os.path.abspath(out_dir)
    parent = os.path.dirname(out_dir)
    try:
        os.makedirs(parent, exist_ok=True)
        if os.path.exists(out_dir) and not os.path.isdir(out_dir):
            raise ValueError(f"output path {out_dir!r} exists and is not a folder")
        staging = tempfile.mkdtemp(prefix=f".{os.path.basename(out_dir)}.", dir=parent)
    except OSError as error:
        raise ValueError(f"cannot write output folder {out_dir!r}: {error.strerror}") from None
    try:
        yield staging
        os.makedirs(out_dir, exist_ok=True)
        names = sorted(os.listdir(staging), key=lambda name: name == final_file)
        for name in names:
            os.replace(os.path.join(staging, name), os.path.join(out_dir, name))
    except OSError as error:
        raise ValueError(f"cannot write output folder {out_dir!r}: {error.strerror}") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def atomic_write_text(path: str, text: str, *, shared: bool = True) -> int:
    """Writes ``text`` to ``path`` at once: into a temporary file beside it, then renamed
    over it, so a reader sees the old file or the new, never part of one. ``shared``: the
    permissions a new file gets from the umask (else ``mkstemp``'s 0600). Returns the size
    in bytes.

    Raises:
        ValueError: ``path`` cannot be written.
    """
    folder = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", dir=folder)
        try:
            with os.fdopen(fd, "w") as f:
                f.write(text)
            if shared:
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.remove(tmp)
            raise
    except OSError as error:
        raise ValueError(f"cannot write {path!r}: {error.strerror}") from None
    return os.path.getsize(path)


def write_json(path: str, data: dict) -> None:
    with open(path, "w") as f:
        json.dump(data, f, indent=2, allow_nan=True)
        f.write("\n")


def write_npz(path: str, arrays: dict[str, np.ndarray]) -> None:
    np.savez_compressed(path, **arrays)
