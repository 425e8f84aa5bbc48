"""hipstab.warmup: cold groups compiled once, free ones first, held ones waited for."""

import threading
import time

import filelock

from hipstab import warmup


def _fake_groups(monkeypatch, tmp_path, calls):
    """Two groups whose 'compilation' writes their index file (as numba's cache would)."""
    def compiler(name):
        def run(model=None, case=None):
            calls.append(name)
            (tmp_path / f"{name}.nbi").write_text("index")
        return run

    monkeypatch.setattr(warmup, "GROUPS", {"a": (compiler("a"), ("m", "a"), "model"),
                                           "b": (compiler("b"), ("m", "b"), "case")})
    monkeypatch.setattr(warmup, "_index_path", lambda module, kernel: tmp_path / f"{kernel}.nbi")


def test_cold_groups_are_compiled_once_and_warm_ones_skipped(monkeypatch, tmp_path):
    calls = []
    _fake_groups(monkeypatch, tmp_path, calls)
    assert warmup.cold_groups() == ["a", "b"]
    assert warmup.compile_groups(model="m") == ["a"] and calls == ["a"]  # b needs a case
    assert warmup.compile_groups(model="m", case="c") == ["b"] and calls == ["a", "b"]
    assert warmup.cold_groups() == [] and warmup.compile_groups(model="m", case="c") == []
    monkeypatch.setenv("HIPSTAB_WARMUP", "0")
    (tmp_path / "a.nbi").unlink()
    assert warmup.compile_groups(model="m", case="c") == [] and calls == ["a", "b"]


def test_a_group_held_by_another_process_is_waited_for_after_the_free_ones(monkeypatch, tmp_path):
    calls = []
    _fake_groups(monkeypatch, tmp_path, calls)
    held = threading.Event()

    def compile_a_elsewhere():  # "a" is being compiled by another holder of its lock
        with filelock.FileLock(str(tmp_path / "hipstab-warmup-a.lock")):
            held.set()
            time.sleep(0.3)
            (tmp_path / "a.nbi").write_text("index")

    t = threading.Thread(target=compile_a_elsewhere)
    t.start()
    held.wait()
    t0 = time.perf_counter()
    assert warmup.compile_groups(model="m", case="c") == ["b"]  # the free one, then waited for "a"
    t.join()
    assert calls == ["b"] and time.perf_counter() - t0 >= 0.25
    assert warmup.cold_groups() == []
