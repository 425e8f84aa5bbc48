"""Error types that the command line turns into exit codes (2: bad input, 1: internal)."""

from __future__ import annotations

import sys


class HipstabError(Exception):
    """Base class of hipstab's own errors."""


class InputError(HipstabError):
    """Bad user input: a case file, an option or a database that does not fit (exit 2).

    ``str(err)`` is one line naming the file, the field and the reason.
    """

    def __init__(self, reason: str, *, file: str | None = None, field: str | None = None):
        self.file, self.field, self.reason = file, field, reason
        where = ": ".join(p for p in (file, field) if p)
        super().__init__(f"{where}: {reason}" if where else reason)


class UnknownPluginError(InputError, LookupError):
    """A model name that no registered plugin provides."""


class PluginAPIError(HipstabError):
    """A plugin built for another hook API version, or with a misspelt hook."""


_WARNED: set[str] = set()


def warn_input(reason: str, *, file: str | None = None, field: str | None = None) -> bool:
    """Print ``hipstab: warning: FILE: FIELD: reason`` on stderr, once per process for the
    same line (a case resolved for every member of an ensemble warns once); whether it was
    printed now."""
    where = ": ".join(p for p in (file, field) if p)
    line = f"hipstab: warning: {where}: {reason}" if where else f"hipstab: warning: {reason}"
    if line in _WARNED:
        return False
    _WARNED.add(line)
    print(line, file=sys.stderr)
    return True
