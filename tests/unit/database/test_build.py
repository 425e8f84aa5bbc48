"""Building databases: layout, resume after a kill, refusal of mismatches, corruption, dask."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import attrs
import numpy as np
import pytest
import zarr

from hipstab.database.build import build_database
from hipstab.database.cache import database_path, ensure_database
from hipstab.database.identity import identity
from hipstab.database.info import database_info
from hipstab.database.lookup import DatabaseLookup
from hipstab.database.grid import StressGrid, TimeGrid
from hipstab.database.synthetic import simulate
from hipstab.support.errors import InputError

from .conftest import store_bytes

ROOT = Path(__file__).resolve().parents[3]


@attrs.frozen
class FailAfter:
    """A trajectory function that dies after ``n`` trajectories (a simulated kill)."""

    n: int
    calls: list = attrs.field(factory=list)
    __wrapped__ = staticmethod(simulate)  # the same trajectory function, for the identity

    def __call__(self, *args, **kwargs):
        if len(self.calls) >= self.n:
            raise KeyboardInterrupt("killed")
        self.calls.append(1)
        return simulate(*args, **kwargs)


def test_layout_and_attributes(built, screw, settings):
    root = zarr.open_group(str(built), mode="r")
    assert root["h_b"].shape == (7, 7, 2, 401) and root["h_b"].chunks == (1, 7, 2, 401)
    assert root["status"].dtype == np.int8 and root["done"][:].all()
    a = root.attrs.asdict()
    for key in ("plugin", "plugin_version", "parameters", "wall", "settings", "code_version",
                "created", "grid", "status_codes"):
        assert key in a
    assert a["settings"]["law"]["s0_plus"] == 0.00132 and a["mesh_plan"] == "default"
    assert a["law"] == a["settings"]["law"] and a["material"] == {"E_MPa": 18000.0, "nu": 0.28}
    assert a["settings"]["sampling_depth_mm"] == 0.005 and a["grid"]["step_MPa"] == 10.0
    t = root["t"][:]
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    # values after a trajectory's end hold its final value
    t_end = root["t_end"][:]
    hb = root["h_b"][:]
    i, j, b = np.argwhere(t_end < 1e3)[0]
    after = t > t_end[i, j, b]
    assert np.all(hb[i, j, b, after] == hb[i, j, b, -1])
    info = database_info(built)
    assert info["completeness"]["complete"] and info["size_bytes"] > 0
    assert sum(info["status_counts"].values()) == 98


def test_resume_after_a_kill_is_byte_identical(tmp_path, screw, settings, built):
    path = tmp_path / "killed.zarr"
    with pytest.raises(KeyboardInterrupt):
        build_database(screw, path, settings=settings, step=10, workers=0,
                       simulate=FailAfter(30), progress=False)
    info = database_info(path)
    assert 0 < info["completeness"]["chunks_done"] < 7
    result = build_database(screw, path, settings=settings, step=10, workers=0,
                            simulate=simulate, progress=False)
    assert result.chunks_computed == 7 - info["completeness"]["chunks_done"]
    assert store_bytes(path) == store_bytes(built)


def test_resume_after_sigkill_of_a_build_process(tmp_path, built):
    path = tmp_path / "sigkill.zarr"
    script = textwrap.dedent(f"""
        from hipstab.database.build import build_database
        from hipstab.database.synthetic import SyntheticSettings, simulate
        from hipstab.registry import get_registry
        m = get_registry().local_model("screw")()
        build_database(m, {str(path)!r}, settings=SyntheticSettings(delay_s=0.02), step=10,
                       workers=0, simulate=simulate, progress=False)
    """)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    deadline = time.time() + 60
    while time.time() < deadline and sum(f.is_file() for f in (path / "done").rglob("*")
                                         if f.name != "zarr.json") < 2:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = database_info(path)["completeness"]["chunks_done"]
    assert 2 <= done < 7
    subprocess.run([sys.executable, "-c", script], env=env, check=True, timeout=120)
    assert database_info(path)["completeness"]["complete"]
    assert store_bytes(path) == store_bytes(built)  # the data arrays (attrs hold the delay)


def test_mismatching_store_is_refused(tmp_path, screw, settings, built):
    with pytest.raises(InputError, match="wall") as err:
        build_database(screw, built, settings=settings, step=10, wall="fixed", workers=0,
                       simulate=simulate, progress=False)
    assert "--force" in str(err.value)
    law = attrs.evolve(settings.law, s0_plus=0.0015)
    other = attrs.evolve(settings, law=law)
    expected = identity(screw, "roller", other, StressGrid(step=10), TimeGrid(), 7)
    with pytest.raises(InputError, match=r"law\.s0_plus = 0\.00132, the case needs 0\.0015") as err:
        DatabaseLookup.open(built, expected=expected)
    assert err.value.field == "law.s0_plus" and str(built) in str(err.value)
    params = identity(attrs.evolve(screw, block_height_mm=2.0), "roller", settings,
                      StressGrid(step=10), TimeGrid(), 7)
    with pytest.raises(InputError, match="parameters.block_height_mm"):
        DatabaseLookup.open(built, expected=params)
    same = identity(screw, "roller", settings, StressGrid(step=10), TimeGrid(), 7)
    DatabaseLookup.open(built, expected=same)
    # --force overwrites
    path = tmp_path / "forced.zarr"
    build_database(screw, path, settings=settings, step=30, workers=0, simulate=simulate,
                   progress=False)
    build_database(screw, path, settings=settings, step=10, workers=0, simulate=simulate,
                   progress=False, force=True)
    assert store_bytes(path) == store_bytes(built)


def test_resume_refuses_a_store_started_by_other_code(tmp_path, screw, settings, monkeypatch):
    identity_module = sys.modules["hipstab.database.identity"]  # (the package exports a function of that name)

    path = tmp_path / "edited.zarr"
    with pytest.raises(KeyboardInterrupt):
        build_database(screw, path, settings=settings, step=10, workers=0,
                       simulate=FailAfter(20), progress=False)
    monkeypatch.setattr(identity_module, "code_fingerprint", lambda model, simulate=None: "edited")
    with pytest.raises(InputError, match="local physics code changed") as err:
        build_database(screw, path, settings=settings, step=10, workers=0, simulate=simulate,
                       progress=False)
    assert err.value.field == "code_fingerprint"


def test_corrupt_and_truncated_stores_are_reported(tmp_path, screw, settings, built):
    import shutil

    path = tmp_path / "corrupt.zarr"
    shutil.copytree(built, path)
    chunk = path / "h_b" / "c" / "3" / "0" / "0" / "0"
    chunk.write_bytes(chunk.read_bytes()[:100])  # truncated chunk file
    with pytest.raises(InputError, match="corrupt"):
        DatabaseLookup.open(path)
    assert database_info(path)["problems"]
    result = build_database(screw, path, settings=settings, step=10, workers=0,
                            simulate=simulate, progress=False)
    assert result.chunks_computed == 1 and result.problems
    assert store_bytes(path) == store_bytes(built)
    (path / "h_b" / "c" / "2" / "0" / "0" / "0").unlink()  # a done chunk gone
    with pytest.raises(InputError, match="corrupt"):
        DatabaseLookup.open(path)
    (path / "zarr.json").write_text("{not json")
    with pytest.raises(InputError, match="corrupt database metadata"):
        DatabaseLookup.open(path)
    with pytest.raises(InputError):
        build_database(screw, path, settings=settings, step=10, workers=0, simulate=simulate,
                       progress=False)
    with pytest.raises(InputError, match="no ingrowth database"):
        DatabaseLookup.open(tmp_path / "nothing")


def test_incomplete_store_is_not_looked_up(tmp_path, screw, settings):
    path = tmp_path / "half.zarr"
    with pytest.raises(KeyboardInterrupt):
        build_database(screw, path, settings=settings, step=10, workers=0,
                       simulate=FailAfter(20), progress=False)
    with pytest.raises(InputError, match="incomplete database"):
        DatabaseLookup.open(path)


def test_two_worker_local_build(tmp_path, screw, settings, built):
    """Two local worker processes write the same bytes as the build in this process."""
    path = tmp_path / "pool.zarr"
    result = build_database(screw, path, settings=settings, step=10, workers=2,
                            simulate=simulate, progress=False)
    assert result.chunks_computed == 7
    assert store_bytes(path) == store_bytes(built)


def test_finish_a_killed_build_on_a_running_scheduler(tmp_path, screw, settings, built):
    from hipstab.support.scaleout import local_cluster

    path = tmp_path / "remote.zarr"
    with pytest.raises(KeyboardInterrupt):
        build_database(screw, path, settings=settings, step=10, workers=0,
                       simulate=FailAfter(40), progress=False)
    with local_cluster(2) as cluster:
        result = build_database(screw, path, settings=settings, step=10, simulate=simulate,
                                scheduler=cluster.scheduler_address, progress=False)
    assert 0 < result.chunks_computed < 7
    assert store_bytes(path) == store_bytes(built)


def test_ensure_database_builds_into_the_cache_or_names_the_command(tmp_path, monkeypatch,
                                                                    screw, settings):
    monkeypatch.setenv("HIPSTAB_CACHE", str(tmp_path / "cache"))
    with pytest.raises(InputError, match=r"hipstab db build screw --step 10 --wall fixed") as e:
        ensure_database(screw, "fixed", settings, 10, build=False)
    assert "--out" in str(e.value) and "missing" in str(e.value)
    path = ensure_database(screw, "fixed", settings, 10, workers=0, simulate=simulate,
                           progress=False)
    assert path == database_path(screw, "fixed", settings, 10, simulate=simulate)
    assert path.parent == tmp_path / "cache" and path.name.startswith("screw-fixed-10MPa-")
    stamp = (path / "done" / "c" / "0" / "0").stat().st_mtime_ns
    assert ensure_database(screw, "fixed", settings, 10, build=False, simulate=simulate) == path
    assert (path / "done" / "c" / "0" / "0").stat().st_mtime_ns == stamp
    other = database_path(screw, "roller", settings, 10, simulate=simulate)
    assert other != path
    lookup = DatabaseLookup.for_model(screw, "fixed", settings, 10, build=False, simulate=simulate)
    assert lookup.attrs["wall"] == "fixed"
