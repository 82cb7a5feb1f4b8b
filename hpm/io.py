"""Atomic writes (an artifact either exists complete or not at all), and torch files: model
files and training checkpoints."""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path

import torch


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, shared: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside `path`; rename it onto `path` only if the block succeeds,
    the file and then the rename synced to disk.

    The temporary name (hidden: `.<stem>.<random>.tmp<suffix>`) keeps the final suffix (numpy
    and pandas pick formats by suffix); a complete write removes what a killed one left, unless
    `shared`: a file that several processes may write at once (a cache of the same content),
    whose other temporaries may be theirs, still being written. The file gets the mode any new
    file gets under the user's umask (mkstemp's is 0600, which would survive the rename and hide
    results from the rest of a group on a shared cluster).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~_umask())
        _sync(tmp_path)  # the bytes on disk before the name: a crash after the rename leaves them whole
        os.replace(tmp_path, path)
        _sync(path.parent)  # and the rename itself (a node crash on a cluster's file system can undo it)
        if not shared:
            _remove_stale_temporaries(path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def cpu_state(state: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """A state dict detached and on the CPU, as it is saved."""
    return {k: v.detach().cpu() for k, v in state.items()}


def save_torch(state, path: str | os.PathLike) -> None:
    """torch.save, atomically, and the same bytes for the same state: given a path, torch names
    the archive's folder after the (temporary, random) file name; given a file, "archive"."""
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        torch.save(state, handle)


def load_torch(path: str | os.PathLike):
    """A file save_torch wrote, onto the CPU (it holds configs as well as tensors)."""
    return torch.load(path, map_location="cpu", weights_only=False)


def _remove_stale_temporaries(path: Path) -> None:
    """A writer killed mid-write (SIGKILL: no cleanup runs) leaves its hidden temporary file;
    the next complete write of the same artifact removes it. One job writes each artifact, so
    any other temporary of this path is such a leftover. The match is exact (mkstemp's eight
    random characters): a prefix match would take `mass1.25.npz`'s temporary, which another job
    may be writing, for a leftover of `mass1.npz`."""
    temporary = re.compile(rf"\.{re.escape(path.stem)}\.[a-z0-9_]{{8}}\.tmp{re.escape(path.suffix)}")
    for sibling in path.parent.iterdir():
        if temporary.fullmatch(sibling.name):
            sibling.unlink(missing_ok=True)


def _sync(path: Path) -> None:
    """fsync a file or a folder (the writers have closed their own handles; fsync needs one)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _umask() -> int:
    """The process's umask (os.umask can only be read by setting it, so it is set straight back)."""
    mask = os.umask(0o077)
    os.umask(mask)
    return mask
