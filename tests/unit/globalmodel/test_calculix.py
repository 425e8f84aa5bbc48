"""hipstab's axisymmetric interference-fit contact pressure against CalculiX (marker ``ccx``).

Same mesh (global_axisym, coarse: 26 bone + 13 stem quad8 → CAX8), same materials (bone, steel
stem), same supports (bone bottom u_z = 0, axis u_r = 0), interference δ = 0.01 mm, Coulomb
μ = 1. hipstab applies δ as an initial overclosure of its node-to-node pairs; the CalculiX deck
builds the overlap into the geometry (stem scaled radially by (r_i + δ)/r_i) and resolves it
with surface-to-surface penalty contact (linear pressure-overclosure, 1e7 MPa/mm). Compared:
the interface pressure at mid-length (s ∈ [0.35, 0.65], away from the stem tip and the bone
top) — hipstab's pair pressure vs CalculiX's CPRESS at the bone (slave) nodes — and, as a
second check, σ_rr of the bone at the same nodes. See docs/calculix.md.

Skipped when ``ccx`` is not on PATH (CI). Locally: ``apt-get install calculix-ccx`` and
``pytest -m ccx tests/unit/globalmodel/test_calculix.py -s``.
"""

from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest

from hipstab.globalmodel import two_state_analysis
from hipstab.config.materials import BUILTIN_MATERIALS
from hipstab.plugins.global_axisym.model import AxisymModel

CCX = shutil.which("ccx")

pytestmark = [
    pytest.mark.ccx,
    pytest.mark.skipif(CCX is None, reason="CalculiX (ccx) not on PATH; apt-get install calculix-ccx"),
]

DELTA = 0.01  # mm radial interference
MU = 1.0  # Coulomb coefficient in both models (the spec's default initial f_eff)
WINDOW = (0.35, 0.65)  # mid-length of the interface (arc-length fraction from the bone top)
#: Relative tolerance on the mid-length mean. Measured agreement is ≈0.1% (pressure and σ_rr);
#: the budget covers what legitimately differs: penalty penetration p/K ≈ 1e-4, the stem radius
#: scaled by 1 + δ/r_i = 1.001 instead of a gap offset, CalculiX's expansion of CAX8 to
#: reduced-integration C3D20R vs hipstab's full integration, and surface-to-surface (mortar-like)
#: vs node-to-node lumped contact.
RTOL = 0.02


def _deck_module():
    spec = importlib.util.spec_from_file_location("ccx_deck", Path(__file__).with_name("ccx_deck.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_interference_pressure_matches_calculix(tmp_path):
    deck = _deck_module()
    g = AxisymModel().build("coarse", BUILTIN_MATERIALS["steel"])
    r = two_state_analysis(g, MU, DELTA, loads=np.zeros((g.mesh.n_nodes, 2)))
    assert r.equilibrium, r.reason

    inp = tmp_path / "fit.inp"
    deck.write_deck(inp, g, DELTA, MU)
    run = deck.run_ccx(CCX, inp, timeout=120.0)
    log = run.stdout + run.stderr
    assert run.returncode == 0 and "Job finished" in log and "*ERROR" not in log, log[-3000:]
    res = deck.read_frd(tmp_path / "fit.frd")
    assert "CONTACT" in res and "STRESS" in res, sorted(res)

    s = g.interface.s
    sel = (s >= WINDOW[0] - 1e-9) & (s <= WINDOW[1] + 1e-9)
    bone = g.interface.pairs.bone[sel]
    assert len(bone) >= 5
    # frd CONTACT columns: COPEN, CSLIP1, CSLIP2, CPRESS, CSHEAR1, CSHEAR2 (slave = bone nodes)
    p_ccx = np.array([res["CONTACT"][n + 1][3] for n in bone])
    srr_ccx = np.array([res["STRESS"][n + 1][0] for n in bone])  # SXX = σ_rr, bone-only average
    p_hip = r.rest.pressure[sel]
    srr_hip = r.rest.sigma_n[sel]  # normal = +r: σ_nn = σ_rr

    print(f"\nmid-length interface (s in {WINDOW}), delta = {DELTA} mm, mu = {MU}")
    print("   s      z     p_hipstab  p_ccx    srr_hipstab  srr_ccx  [MPa]")
    for k, n in enumerate(bone):
        print(f"  {s[sel][k]:.2f}  {g.mesh.nodes[n, 1]:6.2f}  {p_hip[k]:8.4f}  {p_ccx[k]:8.4f}"
              f"  {srr_hip[k]:9.4f}  {srr_ccx[k]:9.4f}")
    ph, pc = p_hip.mean(), p_ccx.mean()
    sh, sc = srr_hip.mean(), srr_ccx.mean()
    print(f"  mean pressure: hipstab {ph:.4f}  CalculiX {pc:.4f}  rel. diff {(ph - pc) / pc:+.3%}")
    print(f"  mean sigma_rr: hipstab {sh:.4f}  CalculiX {sc:.4f}  rel. diff {(sh - sc) / sc:+.3%}")

    assert np.all(p_ccx > 0) and np.all(p_hip > 0)
    assert ph == pytest.approx(pc, rel=RTOL)
    assert sh == pytest.approx(sc, rel=RTOL)
