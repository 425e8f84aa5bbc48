"""Faults of the file system and of stored data, through the command line (docs/spec.md §11).

A disk that fills up mid-run gives one line and a run that resumes to the uninterrupted
result; a read-only output directory is refused before any work; a truncated or missing
history chunk is reported by name. (``bench/soak.py --faults`` does the same on real
size-limited and read-only tmpfs mounts.) The interface increments come from the analytic
stand-in of the mechanics tests, so no database is needed.
"""

import errno
import os

import numpy as np
import pytest
import zarr.storage._local as zarr_local

from hipstab.cli.main import main
from hipstab.feedback import lookups
from hipstab.feedback.history import SCALARS, SITE_FIELDS, History

CASE = """
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "steel"
[loads]
axial_N = 10000.0
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
[run]
max_iterations = 4
"""


def grow_or_resorb(g, h, sx, sy, m, dt, dt_max=None):
    rate = np.where(sy < 0, 2e-4, -2e-4) * np.clip(1 - m / 0.1, 0, 1) ** (sy < 0)
    return np.clip(h + rate * dt, 0.02, 0.48), 0


@pytest.fixture
def case(tmp_path, monkeypatch):
    monkeypatch.setattr(lookups, "make_increment", lambda *a, **k: grow_or_resorb)
    path = tmp_path / "case.toml"
    path.write_text(CASE)
    return path


def _history(path):
    h = History.open(path / "history.zarr")
    out = {f"sites/{k}": h.site(k) for k in SITE_FIELDS}
    out |= {f"scalars/{k}": h.scalar(k) for k in SCALARS if k not in ("t_global_s", "t_local_s")}
    return h.n_committed, out


def test_disk_full_mid_run_is_one_line_and_the_run_resumes(case, tmp_path, monkeypatch, capsys):
    import hipstab.feedback.history as history_module

    assert main(["run", str(case), "--out", str(tmp_path / "ref"), "--quiet"]) == 0
    real_put, calls = zarr_local._put, {"n": 0}
    monkeypatch.setattr(history_module, "ROWS_PER_CHUNK", 2)  # rows 0-1 in c/0, 2-3 in c/1

    def filling_up(path, value, exclusive=False):
        if "history.zarr" in str(path) and "/c/1" in str(path).replace(os.sep, "/"):
            calls["n"] += 1  # the disk is full from the second chunk (third row) on
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_put(path, value, exclusive)

    monkeypatch.setattr(zarr_local, "_put", filling_up)
    capsys.readouterr()
    out = tmp_path / "full"
    assert main(["run", str(case), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "disk full" in err and f"hipstab resume {out}" in err
    # a chunk's writes go out together (issued at once on zarr's loop): every one of them may
    # meet the full disk, but the run stops at that chunk — nothing after it is written, and
    # the rows of the chunk before it stay committed
    assert calls["n"] >= 1 and not list(out.rglob("*.partial"))
    assert not [p for p in (out / "history.zarr").rglob("*") if "/c/2" in p.as_posix()]
    assert History.open(out / "history.zarr").n_committed == 2
    monkeypatch.setattr(zarr_local, "_put", real_put)  # space is back
    assert main(["resume", str(out), "--quiet"]) == 0
    (na, a), (nb, b) = _history(tmp_path / "ref"), _history(out)
    assert na == nb == 4
    for name in a:
        assert a[name].tobytes() == b[name].tobytes(), name


def test_read_only_output_directory_is_refused_before_any_work(case, tmp_path, monkeypatch, capsys):
    import hipstab.support.outdir as outdir

    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:  # root writes through permission bits: make the probe see EROFS
        def read_only(*args, **kwargs):
            raise OSError(errno.EROFS, "Read-only file system")

        monkeypatch.setattr(outdir.tempfile, "mkstemp", read_only)
    else:
        ro.chmod(0o555)
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('base = "case.toml"\n[parameters]\n"run.max_iterations" = [1, 2]\n')
    for args in (["run", str(case), "--out", str(ro / "run")],
                 ["db", "build", "screw", "--step", "30", "--workers", "0", "--out", str(ro / "d.zarr")],
                 ["sweep", str(sweep), "--workers", "0", "--out", str(ro / "sw")],
                 ["analyze", str(case), "--out", str(ro / "a")],
                 ["local", "run", "screw", "--sigma-x", "0", "--sigma-y", "-10", "--h0", "0.3",
                  "--out", str(ro / "l")]):
        quiet = ["--quiet"] if args[0] in ("run", "db", "sweep") else []
        assert main(args + quiet) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "output directory is not writable" in err, err
        assert "--out" in err
    assert list(ro.iterdir()) == []


def test_damaged_history_chunks_are_reported_by_name(case, tmp_path, capsys, monkeypatch):
    import hipstab.feedback.history as history_module

    monkeypatch.setattr(history_module, "ROWS_PER_CHUNK", 1)  # the layout before 2026-12-15
    out = tmp_path / "r"
    assert main(["run", str(case), "--out", str(out), "--quiet"]) == 0
    chunk = out / "history.zarr" / "sites" / "f_eff" / "c" / "1" / "0"
    chunk.write_bytes(chunk.read_bytes()[:10])  # truncated
    capsys.readouterr()
    for command in (["report", str(out)], ["resume", str(out)]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1
        assert "sites/f_eff" in err and "row 1 (iteration 2) does not decode" in err
    chunk.unlink()  # missing
    assert main(["report", str(out)]) == 2
    err = capsys.readouterr().err
    assert "sites/f_eff" in err and "chunk of row 1 (iteration 2) is missing" in err
    marker = out / "history.zarr" / "committed" / "c" / "0"
    marker.write_bytes(b"\x00garbage")
    assert main(["report", str(out)]) == 2
    assert "commit markers do not decode" in capsys.readouterr().err
