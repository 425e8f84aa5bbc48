"""The run-directory lock: OS lock + owner record, and its stale-lock takeover rule."""

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from hipstab.support.errors import InputError
from hipstab.feedback.history import LOCK_FILE, RunLock, process_identity

HOLD = """
import sys, time
from hipstab.feedback.history import RunLock
with RunLock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(120)
"""


def _owner(**over):
    return {**process_identity(), "started": time.time(), "heartbeat": time.time(), **over}


def test_a_live_holder_is_refused_and_a_killed_one_taken_over(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path)], stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        with pytest.raises(InputError, match="another run") as err:
            with RunLock(tmp_path):
                pass
        msg = str(err.value)
        assert f"pid {proc.pid}" in msg and socket.gethostname() in msg
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    left = json.loads((tmp_path / LOCK_FILE).read_text())
    assert left["pid"] == proc.pid  # kill -9 left its record behind
    with RunLock(tmp_path):
        assert json.loads((tmp_path / LOCK_FILE).read_text())["pid"] == os.getpid()
    assert not (tmp_path / LOCK_FILE).exists()


def test_a_second_lock_in_the_same_process_is_refused(tmp_path):
    with RunLock(tmp_path):
        with pytest.raises(InputError, match="another run"):
            RunLock(tmp_path).__enter__()
    with RunLock(tmp_path):  # released: free again
        pass


def test_a_lock_of_another_host_is_refused_while_its_heartbeat_is_fresh(tmp_path):
    (tmp_path / LOCK_FILE).write_text(json.dumps(_owner(host="node17.cluster", pid=4242)))
    with pytest.raises(InputError) as err:
        with RunLock(tmp_path):
            pass
    assert "pid 4242 on host node17.cluster" in str(err.value)
    assert f"older than {RunLock.STALE_S:g} s" in str(err.value)
    stale = time.time() - RunLock.STALE_S - 5
    (tmp_path / LOCK_FILE).write_text(json.dumps(_owner(host="node17.cluster", pid=4242,
                                                        heartbeat=stale)))
    with RunLock(tmp_path):
        assert json.loads((tmp_path / LOCK_FILE).read_text())["host"] == socket.gethostname()


def test_same_host_records_dead_reused_or_unreadable_are_taken_over(tmp_path):
    parent = os.getppid()  # alive, and not holding the OS lock
    live = _owner(pid=parent, pid_start=process_identity(parent)["pid_start"])
    (tmp_path / LOCK_FILE).write_text(json.dumps(live))
    with pytest.raises(InputError, match="process alive"):
        with RunLock(tmp_path):
            pass
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    for record in (_owner(pid=dead.pid, pid_start=None),  # no such process
                   {**live, "pid_start": "1"},            # the pid now belongs to another process
                   {**live, "boot_id": "another-boot"}):  # written before a reboot
        (tmp_path / LOCK_FILE).write_text(json.dumps(record))
        with RunLock(tmp_path):
            pass
    (tmp_path / LOCK_FILE).write_text('{"host": "x", "pi')  # killed while writing it
    with RunLock(tmp_path):
        pass


def test_the_heartbeat_is_refreshed_while_held(tmp_path, monkeypatch):
    monkeypatch.setattr(RunLock, "HEARTBEAT_S", 0.05)
    with RunLock(tmp_path):
        first = json.loads((tmp_path / LOCK_FILE).read_text())["heartbeat"]
        deadline = time.time() + 5
        while json.loads((tmp_path / LOCK_FILE).read_text())["heartbeat"] == first:
            assert time.time() < deadline, "heartbeat not refreshed"
            time.sleep(0.02)
