"""Does ``[run] remesh = true`` work on every shipped case? For each case file in ``cases/``
(or the ones named), the initial bone is built and meshed anew as a run with remeshing would
(``hipstab.feedback.case_analysis.build_geometry``): the size taken, the node counts before and
after and the time, or the one-line refusal.

    python bench/remesh_shipped.py [cases/table8/case1.toml ...]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import attrs

from hipstab.config.case import load_case
from hipstab.config.resolve import resolve
from hipstab.feedback.case_analysis import build_geometry
from hipstab.support.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


def main(paths: list[str]) -> None:
    files = [Path(p) for p in paths] or sorted((ROOT / "cases").rglob("*.toml"))
    print(f"{'case':40s} {'result':10s} {'size mm':>8s} {'nodes':>13s} {'s':>6s}")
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
        try:
            g = build_geometry(resolved, str(rel))
        except InputError as exc:
            print(f"{str(rel):40s} refused    {exc}")
            continue
        print(f"{str(rel):40s} {'remeshed':10s} {g.info['remesh_size_mm']:8.3g} "
              f"{built.mesh.n_nodes:6d}→{g.mesh.n_nodes:<6d} {time.perf_counter() - t0:6.1f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
