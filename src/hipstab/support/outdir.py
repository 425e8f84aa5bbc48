"""Output directories: refused before any work when they cannot be written, and the
one-line message of a disk that fills up during the work.

>>> import errno
>>> print(disk_full_message(OSError(errno.ENOSPC, "No space left on device", "/runs/a/x")))
/runs/a/x: disk full (No space left on device); free some space and run the same command again: it resumes where it stopped
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from hipstab.support.errors import InputError

DISK_FULL = (errno.ENOSPC, errno.EDQUOT)


def check_writable(out: str | Path, field: str | None = None) -> None:
    """:class:`InputError` unless files can be created in ``out`` (or, if it does not exist
    yet, in its nearest existing parent). Checked by writing a probe file, so a read-only
    mount is caught even for root."""
    out = Path(out)
    target = out
    while not target.exists() and target != target.parent:
        target = target.parent
    if not target.is_dir():
        raise InputError(f"{target} is not a directory", file=str(out), field=field)
    try:
        fd, probe = tempfile.mkstemp(prefix=".hipstab-write-probe-", dir=target)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        where = "" if target == out else f" ({target})"
        raise InputError(f"output directory is not writable{where}: {exc.strerror}",
                         file=str(out), field=field) from None


def disk_full_message(exc: OSError, again: str = "run the same command again") -> str:
    """The one line printed for a write that failed because the disk is full."""
    where = f"{exc.filename}: " if exc.filename else ""
    return (f"{where}disk full ({exc.strerror or os.strerror(exc.errno)}); free some space and "
            f"{again}: it resumes where it stopped")


@contextlib.contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, so writers that go by it still do)
    renamed onto ``path`` when the block ends without an error: neither a reader nor a kill
    ever sees a half-written file."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
