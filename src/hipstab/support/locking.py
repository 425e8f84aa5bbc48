"""An operating-system file lock that removes its lock file when released.

:class:`filelock.FileLock` leaves its (empty) lock file behind on Unix, and deleting it
after release races with a process that opened the file meanwhile. :class:`LockFile` takes
``flock`` on the file, then checks that the path still names the file it locked (a holder
that released and unlinked it in between leaves the waiter with an orphan inode: it closes
and tries again), and unlinks the file *before* releasing. The kernel releases the lock when
its process dies, however it dies; a file left by a killed holder is locked again and
removed by the next one. Linux and other POSIX systems (``fcntl``).
"""

from __future__ import annotations

import errno
import fcntl
import os
import time
from pathlib import Path


class LockTimeout(TimeoutError):
    """The lock is held by someone else (after ``timeout`` seconds)."""


class LockFile:
    """Exclusive lock on ``path`` (created if missing, removed on release).

    ``timeout`` 0: refuse at once with :class:`LockTimeout` if held; ``None``: wait as long
    as needed; otherwise wait up to that many seconds. Not re-entrant.
    """

    POLL_S = 0.05

    def __init__(self, path: str | Path, timeout: float | None = 0.0):
        self.path = Path(path)
        self.timeout = timeout
        self._fd: int | None = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def acquire(self) -> LockFile:
        """Take the lock (see the class); OSError if the file cannot be created."""
        deadline = None if self.timeout is None else time.monotonic() + self.timeout
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    raise
                if deadline is not None and time.monotonic() >= deadline:
                    raise LockTimeout(f"{self.path} is locked") from None
                time.sleep(self.POLL_S)
                continue
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self._fd = fd
                return self
            os.close(fd)  # locked an inode its holder has unlinked: take the new file

    def release(self) -> None:
        """Remove the lock file, then release the lock (a no-op when not held)."""
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)  # closing the last descriptor releases the flock
            self._fd = None

    def __enter__(self) -> LockFile:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
