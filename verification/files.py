"""Files: atomic writes with ordinary permissions, and an exclusive lock on an output folder."""

from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


class FolderBusy(Exception):
    """Another process holds the lock of an output folder."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_target(path: Path, suffix: str = "") -> Iterator[Path]:
    """A temporary path beside ``path``, renamed onto it when the block ends without error.

    The file gets the permissions an ordinary ``open(path, "w")`` would give it (``0o666``
    less the umask), not the ``0o600`` of :func:`tempfile.mkstemp`. On error nothing is left.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, then rename."""
    with atomic_target(path) as temporary:
        temporary.write_bytes(data)


def check_writable(folder: Path) -> None:
    """Create ``folder`` if needed and make sure files can be written into it.

    Raises
    ------
    OSError
        If it is not a folder or cannot be written, with the reason.
    """
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"{folder} exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryFile(dir=folder):
        pass


@contextlib.contextmanager
def exclusive(folder: Path) -> Iterator[None]:
    """Hold ``folder/.lock`` for the block, so that two runs never write one folder at once.

    Raises
    ------
    FolderBusy
        If another process holds it.
    """
    with open(folder / ".lock", "a+b") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as error:
            raise FolderBusy(
                f"another run is writing to {folder} (it holds {lock.name})"
            ) from error
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
