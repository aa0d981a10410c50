"""Result files written atomically, with a checksum beside each file a resumed run reads back.

Atomic: a temporary file in the same directory, fsync, rename, fsync the folder. A reader (a resumed
sweep, another process) sees either the old file or the whole new one, never a part, even if the
writer is killed or the machine loses power mid-write. A temporary file a kill left behind is named
``.<name>.<pid>.tmp`` and is never read as a result.

Checksummed (``checksum=True``): after the file, its SHA-256 is written, atomically too, to
``<name>.sha256`` beside it in ``sha256sum``'s format (so ``sha256sum -c`` checks it by hand).
:func:`read_verified` returns a file's text only if it still has that checksum, so a file changed after
it was written (a changed digit, a cut line, a file edited or copied over) is caught even where it still
parses. A kill between the two writes leaves a missing or stale checksum: the file is then refused too,
never trusted.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from pathlib import Path

import pandas as pd

#: The suffix of the checksum file written beside a checksummed file.
CHECKSUM_SUFFIX = ".sha256"


class ChecksumError(ValueError):
    """A file has no readable checksum beside it, or no longer matches it (the message names the file)."""


def write_text(path: str | os.PathLike[str], text: str, *, checksum: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically, then with ``checksum`` its SHA-256 beside it (module
    docstring); returns the path."""
    target = Path(path)
    data = text.encode("utf-8")
    _write_bytes(target, data)
    if checksum:
        digest = hashlib.sha256(data).hexdigest()
        _write_bytes(checksum_path(target), f"{digest}  {target.name}\n".encode("ascii"))
    return target


def write_csv(frame: pd.DataFrame, path: str | os.PathLike[str], *, checksum: bool = False) -> Path:
    """``frame.to_csv(path, index=False)``, atomically (and with ``checksum``, checksummed)."""
    return write_text(path, frame.to_csv(index=False), checksum=checksum)


def checksum_path(path: str | os.PathLike[str]) -> Path:
    """Where the checksum of ``path`` is written: ``<name>.sha256`` beside it."""
    target = Path(path)
    return target.with_name(target.name + CHECKSUM_SUFFIX)


def read_verified(path: str | os.PathLike[str]) -> str:
    """The text of ``path``, written by :func:`write_text` with ``checksum=True``, after checking it.

    Raises
    ------
    ChecksumError
        Naming ``path``, if its checksum file is missing or unreadable, or its SHA-256 is not the one
        recorded there (the file changed after it was written).
    FileNotFoundError
        If ``path`` itself does not exist.
    """
    target = Path(path)
    data = target.read_bytes()
    recorded_in = checksum_path(target)
    try:
        recorded = recorded_in.read_text(encoding="ascii").split()[0]
    except (OSError, IndexError, UnicodeDecodeError) as exc:
        raise ChecksumError(f"{target} has no readable checksum in {recorded_in.name}") from exc
    actual = hashlib.sha256(data).hexdigest()
    if actual != recorded:
        raise ChecksumError(
            f"{target} does not match its checksum (sha256 {actual[:12]}..., {recorded_in.name} records "
            f"{recorded[:12]}...): it changed after it was written"
        )
    return data.decode("utf-8")


def _write_bytes(target: Path, data: bytes) -> None:
    """``data`` to ``target`` through a temporary file, fsync and rename, then the folder synced."""
    partial = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        with open(partial, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(partial, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            partial.unlink()
    _sync_directory(target.parent)


def _sync_directory(folder: Path) -> None:
    """The rename itself made durable (POSIX); a no-op where directories cannot be opened (Windows)."""
    try:
        descriptor = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(descriptor)
    finally:
        os.close(descriptor)
