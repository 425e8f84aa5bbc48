"""One cache, many users: a missing database needed by two processes at once is built once
and used by both; a complete store is used without a write; a corrupt chunk is found by
``hipstab db verify`` and recomputed by ``--repair`` to the bytes of an intact build."""

import os
import subprocess
import sys
import textwrap
import time

from hipstab.cli.main import main
from hipstab.database.build import build_database
from hipstab.database.cache import ensure_database, is_complete
from hipstab.database.synthetic import SyntheticSettings, simulate

from .conftest import store_bytes

NEEDS_DB = textwrap.dedent("""
    import os, sys, time
    from pathlib import Path
    import hipstab.database.build as build
    from hipstab.database.cache import ensure_database
    from hipstab.database.synthetic import SyntheticSettings, simulate
    from hipstab.registry import get_registry

    log, go = Path(sys.argv[2]), Path(sys.argv[3])
    real = build.compute_chunk

    def counted(spec, row, col0, col1):      # one line per chunk computed, slowed down so
        time.sleep(0.1)                       # the two processes overlap
        with log.open("a") as f:
            f.write(f"{os.getpid()} {row} {col0}\\n")
        return real(spec, row, col0, col1)

    build.compute_chunk = counted
    while not go.exists():
        time.sleep(0.005)
    path = ensure_database(get_registry().local_model("screw")(), "roller", SyntheticSettings(),
                           10.0, root=Path(sys.argv[1]), workers=0, simulate=simulate,
                           progress=False)
    print(path)
""")


def test_two_processes_needing_one_missing_database_build_it_once(tmp_path):
    root, log, go = tmp_path / "cache", tmp_path / "chunks.log", tmp_path / "go"
    procs = [subprocess.Popen([sys.executable, "-c", NEEDS_DB, str(root), str(log), str(go)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    time.sleep(0.5)
    go.touch()
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e[-2000:] for _, e in outs]
    paths = {o.strip() for o, _ in outs}
    assert len(paths) == 1  # both use the same store
    chunks = [tuple(line.split()[1:]) for line in log.read_text().splitlines()]
    assert len(chunks) == 7 and len(set(chunks)) == 7  # 7 σx rows × 1 chunk: each once
    path = paths.pop()
    assert is_complete(__import__("pathlib").Path(path))
    assert sorted(x.name for x in root.iterdir()) == [os.path.basename(path)]  # no lock left


def test_a_complete_cached_database_is_used_without_writing(tmp_path, screw):
    root = tmp_path / "cache"
    path = ensure_database(screw, "roller", SyntheticSettings(), 30.0, root=root, workers=0,
                           simulate=simulate, progress=False)
    before = {p: (p.stat().st_mtime_ns, p.stat().st_size) for p in root.rglob("*")}
    again = ensure_database(screw, "roller", SyntheticSettings(), 30.0, root=root, workers=0,
                            simulate=simulate, progress=False, build=False)
    assert again == path
    assert {p: (p.stat().st_mtime_ns, p.stat().st_size) for p in root.rglob("*")} == before


def test_verify_finds_a_corrupt_chunk_and_repair_restores_the_bytes(tmp_path, screw, capsys):
    path = tmp_path / "db.zarr"
    build_database(screw, path, settings=SyntheticSettings(), step=10, workers=0,
                   simulate=simulate, progress=False)
    intact = store_bytes(path)
    chunk = path / "h_m" / "c" / "3" / "0" / "0" / "0"
    chunk.write_bytes(chunk.read_bytes()[:40])  # a truncated chunk file
    assert main(["db", "verify", str(path), "--samples", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "integrity" in err[0] and "row 3" in err[0] and "--repair" in err[0]
    assert main(["db", "verify", str(path), "--samples", "2", "--repair"]) == 0
    assert store_bytes(path) == intact


def _build_in_worker(root: str, log: str, go: str) -> str:
    """A dask task: wait for ``go``, then need the synthetic 10 MPa screw database (each
    chunk computed is logged with the worker's pid, slowed so the two workers overlap)."""
    import os
    import time
    from pathlib import Path

    import hipstab.database.build as build
    from hipstab.database.cache import ensure_database
    from hipstab.database.synthetic import SyntheticSettings, simulate
    from hipstab.registry import get_registry

    real = build.compute_chunk

    def counted(spec, row, col0, col1):
        time.sleep(0.1)
        with open(log, "a") as f:
            f.write(f"{os.getpid()} {row} {col0}\n")
        return real(spec, row, col0, col1)

    build.compute_chunk = counted
    try:
        while not Path(go).exists():
            time.sleep(0.005)
        return str(ensure_database(get_registry().local_model("screw")(), "roller",
                                   SyntheticSettings(), 10.0, root=Path(root), workers=0,
                                   simulate=simulate, progress=False))
    finally:
        build.compute_chunk = real


def test_two_dask_workers_needing_one_missing_database_build_it_once(tmp_path):
    import cloudpickle
    from distributed import Client

    from hipstab.support.scaleout import local_cluster

    root, log, go = tmp_path / "cache", tmp_path / "chunks.log", tmp_path / "go"
    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the task, by value
    try:
        with local_cluster(2) as cluster, Client(cluster) as client:
            workers = list(client.scheduler_info()["workers"])
            assert len(workers) == 2
            futures = [client.submit(_build_in_worker, str(root), str(log), str(go), pure=False,
                                     workers=[w]) for w in workers]
            time.sleep(0.5)
            go.touch()
            paths = set(client.gather(futures))
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert len(paths) == 1
    lines = [line.split() for line in log.read_text().splitlines()]
    chunks = [tuple(x[1:]) for x in lines]
    assert len(chunks) == 7 and len(set(chunks)) == 7  # each chunk once, by one worker
    path = paths.pop()
    assert is_complete(__import__("pathlib").Path(path))
    assert sorted(x.name for x in root.iterdir()) == [os.path.basename(path)]  # no lock left
