"""The short fault soak (``bench/soak.py``): kill -9 of the whole process group at random
moments until two kills have landed, for ``hipstab db build``, ``run`` and ``sweep``; every resume
ends byte-identical to an uninterrupted run (timing columns aside)."""

import json
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "bench" / "soak.py"


def test_kill_and_resume_soak_matches_uninterrupted_runs(tmp_path):
    proc = subprocess.run([sys.executable, str(BENCH), "--kills", "2", "--iterations", "3",
                           "--step", "30", "--sweep-workers", "0", "--build-workers", "0", "--seed", "3", "--json",
                           "--work", str(tmp_path)], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout)
    by = {r["command"]: r for r in report["soak"]}
    assert set(by) == {"hipstab db build", "hipstab run", "hipstab sweep"}
    for name, r in by.items():
        assert r["kills"] == r["resumes"] == 2, r  # (8 attempts at most: never hit in practice)
        assert r["mismatches"] == 0 and not r["mismatched"], r
    finished = {name: 1 + r["finished_before_kill"] for name, r in by.items()}  # results compared
    assert by["hipstab db build"]["arrays_compared"] == 10 * finished["hipstab db build"]
    assert by["hipstab run"]["arrays_compared"] >= 30 * finished["hipstab run"]
    assert by["hipstab sweep"]["arrays_compared"] >= 60 * finished["hipstab sweep"]
