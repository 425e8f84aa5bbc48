"""One call run in a process forked early, its arguments sent when they exist.

``hipstab analyze`` spends as long importing matplotlib and drawing its figure as it spends
importing the solver and solving. :class:`Forked` forks at start-up; the child runs
``prepare`` (the slow imports) while the parent works, then waits for one call, ``func(*args)``,
pickled by :meth:`Forked.submit` (``func`` by reference, ``args`` plain data), and exits.
:meth:`Forked.join` waits for it and raises :class:`ForkedError` with the child's traceback
if the call failed. Where ``os.fork`` does not exist, the call runs in the caller at submit.
Use it as a context manager: leaving the block by an exception kills the child, so an error
is reported as soon as the parent has it.
"""

from __future__ import annotations

import os
import pickle
import signal
import socket
import sys
import traceback
from collections.abc import Callable


class ForkedError(RuntimeError):
    """The forked call raised; the message ends with the child's traceback."""


class Forked:
    def __init__(self, prepare: Callable[[], None], what: str = "the forked call"):
        self.what = what
        self.pid = None
        if not hasattr(os, "fork"):
            return
        # a socket, not a pipe: a send to an ended child must fail with EPIPE, not raise
        # SIGPIPE in a process (a test runner, say) that has restored its default action
        self._send, to_child = socket.socketpair()
        self._report, from_child = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the child: never returns, never flushes the parent's buffers
            self._send.close()
            os.close(self._report)
            code = 1
            try:
                prepare()
                with to_child.makefile("rb") as fh:
                    payload = fh.read()
                if payload:
                    func, args = pickle.loads(payload)
                    func(*args)
                code = 0
            except BaseException:  # noqa: BLE001 - reported to the parent, whatever it was
                # its last 16 kB: a pipe holds 64 kB, and the parent reads only after the exit
                os.write(from_child, traceback.format_exc().encode(errors="replace")[-16384:])
            finally:
                os._exit(code)
        to_child.close()
        os.close(from_child)
        self.pid = pid

    def submit(self, func: Callable, *args) -> None:
        """Run ``func(*args)`` in the child (in the caller without ``os.fork``). At most once."""
        if self.pid is None:
            func(*args)
            return
        payload = pickle.dumps((func, args), protocol=pickle.HIGHEST_PROTOCOL)
        sock, self._send = self._send, None
        try:
            sock.sendall(payload, getattr(socket, "MSG_NOSIGNAL", 0))
        except (BrokenPipeError, ConnectionResetError):  # the child has ended: join() says why
            pass
        finally:
            sock.close()

    def join(self) -> None:
        """Wait for the child; :class:`ForkedError` if its call raised."""
        if self.pid is None:
            return
        if self._send is not None:   # nothing submitted: the child reads end of file and exits
            self._send.close()
            self._send = None
        _, status = os.waitpid(self.pid, 0)
        self.pid = None
        with os.fdopen(self._report, "rb") as fh:
            report = fh.read().decode(errors="replace")
        if os.waitstatus_to_exitcode(status) != 0:
            raise ForkedError(f"{self.what} failed in its process:\n{report or 'killed'}")

    def __enter__(self) -> Forked:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.join()
        elif self.pid is not None:   # the parent's error wins; the child is ended unreported
            os.kill(self.pid, signal.SIGKILL)
            os.waitpid(self.pid, 0)
            self.pid = None
            if self._send is not None:
                self._send.close()
            os.close(self._report)
