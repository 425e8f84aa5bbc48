"""Error types that the command line turns into exit codes (2: bad input, 1: internal)."""

from __future__ import annotations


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
