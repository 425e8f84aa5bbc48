"""Does ``[run] remesh = true`` work on every shipped case? For each case file in ``cases/``
(or the ones named), the initial bone is built and meshed anew as a run with remeshing would
(``hipstab.feedback.case_analysis.build_geometry``): the size taken, the node counts before and
after and the time, or the one-line refusal. A case whose built bone is the same as an
earlier one's (same nodes, elements, regions and interface: the remesh depends on the
outline alone) reports that case's result instead of meshing it again; ``--limit S`` stops
a case's remesh after S seconds of wall time (reported as a timeout).

    python bench/remesh_shipped.py [--limit S] [cases/table8/case1.toml ...]
"""

from __future__ import annotations

import hashlib
import signal
import sys
import time
from pathlib import Path

import attrs
import numpy as np

from hipstab.config.case import load_case
from hipstab.config.resolve import resolve
from hipstab.feedback.case_analysis import build_geometry
from hipstab.support.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


def _bone_key(geometry) -> str:
    """A hash of what the remesh of ``geometry`` depends on."""
    m, h = geometry.mesh, hashlib.sha256()
    for a in (m.nodes, m.elements, m.region, m.thickness, geometry.interface.pairs.bone,
              geometry.interface.pairs.stem):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(repr(sorted((k, np.asarray(v).tolist()) for k, v in geometry.load_sets.items())).encode())
    return h.hexdigest()


def main(argv: list[str]) -> None:
    limit = 0
    if argv[:1] == ["--limit"]:
        limit, argv = int(argv[1]), argv[2:]
    files = [Path(p) for p in argv] or sorted((ROOT / "cases").rglob("*.toml"))
    print(f"{'case':40s} {'result':10s} {'size mm':>8s} {'nodes':>13s} {'s':>6s}")
    seen: dict[tuple, str] = {}
    signal.signal(signal.SIGALRM, _alarm)
    for f in files:
        try:
            case = load_case(f)
        except InputError:
            continue  # a sweep or ensemble file
        rel = f.relative_to(ROOT) if f.is_relative_to(ROOT) else f
        try:
            resolved = resolve(attrs.evolve(case, run=attrs.evolve(case.run, remesh=True)), str(rel))
        except InputError as exc:
            print(f"{str(rel):40s} refused    {exc}")
            continue
        t0 = time.perf_counter()
        built = resolved.global_model.build(case.global_.mesh, resolved.implant, case.global_.mesh_counts)
        key = (type(resolved.global_model).__name__, _bone_key(built), case.run.remesh_size_mm,
               case.run.remesh_surface_size_mm)
        if key in seen:
            print(f"{str(rel):40s} {seen[key]}", flush=True)
            continue
        signal.alarm(limit)
        try:
            g = build_geometry(resolved, str(rel))
            line = (f"{'remeshed':10s} {g.info['remesh_size_mm']:8.3g} "
                    f"{built.mesh.n_nodes:6d}→{g.mesh.n_nodes:<6d} {time.perf_counter() - t0:6.1f}")
        except InputError as exc:
            line = f"refused    {exc}"
        except _Timeout:
            line = f"timeout    no result in {limit} s"
        finally:
            signal.alarm(0)
        seen[key] = line + f" (as {rel})"
        print(f"{str(rel):40s} {line}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
