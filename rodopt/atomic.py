"""Atomic file writes: write to a temporary file in the destination's directory, then
``os.replace`` it over the destination.

A reader never sees a half-written file, and if producing the data fails part-way the
destination keeps its previous content (or stays absent) and no temporary file is left
behind.  ``os.replace`` is atomic only within one file system, hence the temporary file
lives next to the destination, never in ``/tmp``.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import IO, Iterator, Union

PathLike = Union[str, "os.PathLike[str]"]

__all__ = ["atomic_open", "atomic_write_bytes", "atomic_write_text"]


def _umask() -> int:
    # os.umask can only be read by setting it; done once, at import, not per write
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _umask()


@contextlib.contextmanager
def atomic_open(path: PathLike, mode: str = "wb", *, encoding: str | None = None,
                newline: str | None = None) -> Iterator[IO]:
    """Open a temporary file that replaces ``path`` when the ``with`` block exits cleanly.

    Parameters
    ----------
    path : str or path-like
        Destination.  Its directory must exist.
    mode : {"wb", "w"}
        Binary or text.
    encoding, newline : optional
        As for ``open`` in text mode (``encoding`` defaults to UTF-8).

    Yields
    ------
    file object
        Write to it; do not close it.

    Notes
    -----
    If the block raises, the temporary file is removed and the exception propagates; the
    destination is untouched.  On success the data are flushed and fsynced before the
    rename.  A new file gets the permissions ``open`` would give it (``0o666 & ~umask``);
    an existing file keeps its permission bits.
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"mode must be 'wb' or 'w', got {mode!r}")
    dest = Path(os.fspath(path))
    directory = dest.parent if str(dest.parent) else Path(".")
    if not directory.is_dir():
        raise FileNotFoundError(f"cannot write {str(dest)!r}: directory {str(directory)!r} "
                                "does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=directory)
    try:
        if mode == "wb":
            fh = os.fdopen(fd, "wb")
        else:
            fh = os.fdopen(fd, "w", encoding=encoding or "utf-8", newline=newline)
        with fh:
            try:
                perm = dest.stat().st_mode & 0o7777
            except FileNotFoundError:
                perm = 0o666 & ~_UMASK
            os.chmod(tmp, perm)
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, dest)
    except BaseException:
        # includes KeyboardInterrupt: never leave a stray temporary file
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(os.fspath(path))


def atomic_write_text(path: PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (no newline translation); returns the path."""
    with atomic_open(path, "w", encoding=encoding, newline="") as fh:
        fh.write(text)
    return Path(os.fspath(path))
