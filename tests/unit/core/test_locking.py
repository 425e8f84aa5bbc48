"""``LockFile``: exclusive while held (also while its file is removed and made again by
competing holders), refused at once with ``timeout=0``, its file gone after release, a file
left by a killed holder taken over."""

import threading

import pytest

from hipstab.support.locking import LockFile, LockTimeout


def test_competing_holders_are_never_inside_together_and_leave_no_file(tmp_path):
    path = tmp_path / "x.lock"
    inside, worst, rounds = [0], [0], 40
    guard = threading.Lock()

    def work():
        for _ in range(rounds):
            with LockFile(path, timeout=None):
                with guard:
                    inside[0] += 1
                    worst[0] = max(worst[0], inside[0])
                threading.Event().wait(0.0005)
                with guard:
                    inside[0] -= 1

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert worst[0] == 1
    assert not path.exists()


def test_a_held_lock_is_refused_at_once_and_released_without_its_file(tmp_path):
    path = tmp_path / "x.lock"
    first = LockFile(path).acquire()
    with pytest.raises(LockTimeout):
        LockFile(path, timeout=0).acquire()
    with pytest.raises(LockTimeout):
        LockFile(path, timeout=0.1).acquire()
    first.release()
    assert not path.exists()
    with LockFile(path, timeout=0) as again:
        assert again.held and path.exists()
    assert not path.exists()


def test_a_file_left_by_a_killed_holder_is_taken_over(tmp_path):
    path = tmp_path / "x.lock"
    path.write_text("")  # a holder killed -9: the file stays, the kernel dropped its lock
    with LockFile(path, timeout=0):
        pass
    assert not path.exists()


def test_the_stop_line_names_the_iteration_and_the_command():
    import signal

    from hipstab.support.stopping import StopRequested

    assert (StopRequested(signal.SIGTERM, 12).line("hipstab resume runs/a")
            == "stopped by SIGTERM after iteration 12 (saved); continue with: hipstab resume runs/a")
    assert (StopRequested(signal.SIGINT, 0).line("x")
            == "stopped by SIGINT before its first iteration; continue with: x")
    assert StopRequested(signal.SIGTERM).line() == ("stopped by SIGTERM; continue with: run the "
                                                    "same command again")
