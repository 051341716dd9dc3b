"""Output folders and files reach the disk whole: what ``atomic_output_dir`` and
``atomic_file`` write is synced before it takes the old one's place."""

import os

import pytest

from satrise_drake.outputs import files


@pytest.fixture
def synced(monkeypatch):
    """The paths ``os.fsync`` was called on (through the files module)."""
    paths = []
    real = os.fsync

    def record(fd):
        paths.append(os.path.realpath(os.readlink(f"/proc/self/fd/{fd}")))
        return real(fd)

    monkeypatch.setattr(files.os, "fsync", record)
    return paths


def test_every_file_of_an_output_folder_and_its_folders_are_synced(tmp_path, synced):
    out = tmp_path / "out"
    with files.atomic_output_dir(str(out)) as staging:
        for name in ("summary.json", "log.npz"):
            with open(os.path.join(staging, name), "w") as f:
                f.write(name)
        os.makedirs(os.path.join(staging, "sub"))
        with open(os.path.join(staging, "sub", "x.txt"), "w") as f:
            f.write("x")
        staged = os.path.realpath(staging)
    names = {os.path.relpath(path, staged) for path in synced if path.startswith(staged)}
    assert {"summary.json", "log.npz", os.path.join("sub", "x.txt"), "sub", "."} <= names
    assert os.path.realpath(tmp_path) in synced  # the rename's folder, after the swap
    assert sorted(os.listdir(out)) == [files.MARKER, "log.npz", "sub", "summary.json"]


def test_a_single_file_is_synced_before_it_replaces_the_old(tmp_path, synced):
    path = tmp_path / "a.txt"
    path.write_text("old")
    files.atomic_write_text(str(path), "new")
    assert path.read_text() == "new"
    folder = os.path.realpath(tmp_path)
    staged = [p for p in synced if p != folder]
    assert staged and all(os.path.dirname(p) == folder for p in staged)  # the file, staged
    assert synced[-1] == folder  # and its folder after the rename
