"""Atomic writes: complete or absent, and readable as the user's umask allows."""

import os
import stat
import tempfile

import pytest

from hpm.io import atomic_path


def test_a_failed_write_leaves_nothing_and_a_finished_one_replaces(tmp_path):
    target = tmp_path / "sub" / "table.csv"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert not target.exists() and list(target.parent.iterdir()) == []
    with atomic_path(target) as tmp:
        assert tmp.suffix == ".csv" and tmp.parent == target.parent
        tmp.write_text("whole")
    assert target.read_text() == "whole" and [p.name for p in target.parent.iterdir()] == ["table.csv"]


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_results_get_the_users_umask_not_mkstemps_0600(tmp_path, umask, mode):
    previous = os.umask(umask)
    try:
        with atomic_path(tmp_path / "returns.csv") as tmp:
            tmp.write_text("x")
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "returns.csv").stat().st_mode) == mode


def test_a_complete_write_removes_what_a_killed_writer_left(tmp_path):
    fd, left = tempfile.mkstemp(dir=tmp_path, prefix=".last.", suffix=".tmp.pt")  # a writer of last.pt killed
    os.close(fd)                                                                    # before its rename
    other = tmp_path / ".model.xyz.tmp.pt"  # another artifact's: not this write's to remove
    other.write_bytes(b"half")
    with atomic_path(tmp_path / "last.pt") as tmp:
        tmp.write_bytes(b"whole")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".model.xyz.tmp.pt", "last.pt"]


def test_a_complete_write_leaves_another_jobs_temporary_of_a_longer_name(tmp_path):
    """mass1.npz and mass1.25.npz are two settings' data, written by two jobs at once: finishing
    the first must not take the second's temporary for a leftover of its own."""
    with atomic_path(tmp_path / "mass1.25.npz") as longer:
        longer.write_bytes(b"being written")
        with atomic_path(tmp_path / "mass1.npz") as shorter:
            shorter.write_bytes(b"done")
        assert longer.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mass1.25.npz", "mass1.npz"]


def test_two_writers_of_a_shared_file_at_once_both_finish(tmp_path):
    """A cache any job may fill (the MuJoCo model file without its deprecated attribute): two jobs
    that find it missing write it at once, and the first to finish must not remove the second's
    temporary, as a complete write of a one-writer artifact does."""
    target = tmp_path / "model.xml"
    with atomic_path(target, shared=True) as second:
        second.write_text("<mujoco/>")
        with atomic_path(target, shared=True) as first:
            first.write_text("<mujoco/>")
        assert second.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["model.xml"] and target.read_text() == "<mujoco/>"
    with pytest.raises(FileNotFoundError):  # what a one-writer artifact's cleanup does to such a second writer
        with atomic_path(target) as second:
            second.write_text("<mujoco/>")
            with atomic_path(target) as first:
                first.write_text("<mujoco/>")


def test_the_file_is_synced_before_the_rename_and_the_folder_after(tmp_path, monkeypatch):
    """A node crash after the rename must not leave an empty model or checkpoint under its final name."""
    import hpm.io

    events, real_replace, real_fsync = [], os.replace, os.fsync
    monkeypatch.setattr(hpm.io.os, "fsync", lambda fd: events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
                        or real_fsync(fd))
    monkeypatch.setattr(hpm.io.os, "replace", lambda a, b: events.append(("replace", str(b))) or real_replace(a, b))
    target = tmp_path / "model.pt"
    with atomic_path(target) as tmp:
        tmp.write_bytes(b"weights")
    assert [kind for kind, _ in events] == ["fsync", "replace", "fsync"]
    assert events[0][1] == str(tmp) and events[1][1] == str(target) and events[2][1] == str(tmp_path)
