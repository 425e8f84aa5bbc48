"""Markdown of docs/reproduction.md from the numbers of examples/reproduce.py (no computing).

Every verdict is a stated test on those numbers; the criteria are printed with the tables.
"""

from __future__ import annotations

ZERO_MM = 0.002      # |X| below this counts as 0 when comparing signs (Table 1)
TOL_MM = 0.010       # Table 1 agreement: same signs and |Δ| ≤ this for X_m and X_b
H_SCREW = 0.5        # screw tooth height H, mm
COMPLETE = 0.9       # Fig. 13 "almost complete": h/H ≥ this
CORNER = (0.1, 0.0)  # slot mouth corner (sharp cavity centre), mm


def _default_ds():
    from hipstab.local import LocalSettings

    return LocalSettings().sampling_depth_mm


def _find(results, **want):
    keys = ("kind", "sx", "sy", "h0", "wall", "ds", "plan", "step")
    for r in results:
        job = dict(zip(keys, r["job"]))
        if all(job[k] == v for k, v in want.items()):
            return r
    return None


def _sign(x):
    return 0 if abs(x) < ZERO_MM else (1 if x > 0 else -1)


def _t1_ok(r, dm, db):
    if r is None or "h_b" not in r:
        return False
    xm, xb = r["h_m"], r["h_b"]
    return (_sign(xm) == _sign(dm) and _sign(xb) == _sign(db)
            and abs(xm - dm) <= TOL_MM and abs(xb - db) <= TOL_MM)


def _cell(r):
    if r is None:
        return "—"
    if "error" in r:
        return "error"
    return f"{r['h_m']:+.4f} / {r['h_b']:+.4f}" + (" †" if r.get("status") == "step_limit" else "")


def _um(ds):
    return f"{ds * 1000:g} µm"


class Tally:
    def __init__(self):
        self.rows = []

    def add(self, ref, finding, number, verdict, flip=""):
        self.rows.append((ref, finding, number, verdict, flip))

    def counts(self):
        out = {}
        for r in self.rows:
            out[r[3]] = out.get(r[3], 0) + 1
        return out


def _table1(lines, res, rows, ds_list, dflt, tally, step):
    lines += ["## Table 1 — slot, σx = σy = −20 MPa", "",
              f"X_m / X_b in mm (final ingrowth at the mid line / at the wall). Movement limit "
              f"{step} mm per step, mesh of 26 elements (+4 on the corner cavity); `fine` = every "
              "count × 2 (the dissertation's 48-element check). Agreement: the signs of X_m and "
              f"X_b match (|X| < {ZERO_MM} mm counts as 0) and both differ by ≤ {TOL_MM} mm. The "
              "dissertation's \"free\" wall is run as traction-free (`wall = \"free\"`); the roller "
              "wall, this code's earlier reading of it, is shown in its own row.", ""]
    head = "| X_i | wall | corner | dissertation | " + " | ".join(f"d_s {_um(d)}" for d in ds_list)
    head += f" | fine mesh, d_s {_um(dflt)} | verdict (d_s {_um(dflt)}) |"
    lines += [head, "|" + "---|" * (6 + len(ds_list))]
    flips = []
    for xi, wall, corner, dm, db in rows:
        for w in ((wall, "roller") if wall == "free" else (wall,)):
            kind = f"slot:{corner}"
            cells = [_cell(_find(res, kind=kind, h0=xi, wall=w, ds=d, plan="default")) for d in ds_list]
            fine = _find(res, kind=kind, h0=xi, wall=w, ds=dflt, plan="fine")
            ok = [_t1_ok(_find(res, kind=kind, h0=xi, wall=w, ds=d, plan="default"), dm, db) for d in ds_list]
            here = dict(zip(ds_list, ok)).get(dflt, False)
            verdict = "agrees" if here else "disagrees"
            lines.append(f"| {xi} | {w} | {corner} | {dm:+.4f} / {db:+.4f} | " + " | ".join(
                c + (" ✓" if o else "") for c, o in zip(cells, ok)) + f" | {_cell(fine)} | {verdict} |")
            name = f"Table 1, X_i {xi}, {w} wall, corner {corner}"
            if w == wall:
                flip = ""
                if not here:
                    good = [_um(d) for d, o in zip(ds_list, ok) if o]
                    if good:
                        flip = f"agrees at d_s {', '.join(good)}"
                    else:
                        flip = f"nothing of the study: no d_s ({', '.join(_um(d) for d in ds_list)})"
                        if fine is not None and "h_b" in fine:
                            flip += f", not the fine mesh ({_cell(fine)})"
                        if wall == "free":
                            ro = _find(res, kind=kind, h0=xi, wall="roller", ds=dflt, plan="default")
                            flip += f", not the roller wall ({_cell(ro)}: the opposite pattern)"
                    flips.append((name, flip))
                tally.add("§3.2–3.3, Table 1", name.replace("Table 1, ", "") + f": X_m {dm:+.4f}, X_b {db:+.4f} mm",
                          _cell(_find(res, kind=kind, h0=xi, wall=w, ds=dflt, plan="default")), verdict, flip)
    lines += ["", "✓ = agrees at that d_s; † = stopped at the 400-step limit (still creeping). Status of "
              "every run: see `reproduction/results.json`.", ""]
    return flips


def _ds_study(lines, res, ds_list, rows):
    lines += ["## Sampling depth d_s: convergence study", "",
              "The dissertation samples the stimulus \"at points near the surface\" (§2) without a "
              "distance. Screw cell (σx = 0, from h_i = 0.02 mm, roller flank): final h_b / h_m (mm) "
              "for each d_s and mesh plan.", "",
              "| σy (MPa) | plan | " + " | ".join(f"d_s {_um(d)}" for d in ds_list) + " |",
              "|" + "---|" * (2 + len(ds_list))]
    for s in (10.0, 20.0, 25.0):
        for plan in ("default", "fine"):
            cells = [_find(res, kind="screw", sy=-s, h0=0.02, wall="roller", ds=d, plan=plan) for d in ds_list]
            if all(c is None for c in cells):
                continue
            lines.append(f"| −{s:g} | {plan} | " + " | ".join(
                "—" if c is None else f"{c['h_b']:.4f} / {c['h_m']:.4f} ({c['status']})" for c in cells) + " |")
    lines += ["", "Slot Table 1 (8 dissertation rows, traction-free wall for the \"free\" row): rows "
              "agreeing (criterion above) and the largest |ΔX| against the dissertation:", "",
              "| d_s | plan | rows agreeing | max abs ΔX_m | max abs ΔX_b |", "|---|---|---|---|---|"]
    for d in ds_list:
        for plan in ("default", "fine"):
            got = [(_find(res, kind=f"slot:{c}", h0=xi, wall=w, ds=d, plan=plan), dm, db)
                   for xi, w, c, dm, db in rows]
            if any(g is None for g, _, _ in got):
                continue
            ok = sum(_t1_ok(g, dm, db) for g, dm, db in got)
            dxm = max(abs(g["h_m"] - dm) for g, dm, db in got if "h_m" in g)
            dxb = max(abs(g["h_b"] - db) for g, dm, db in got if "h_b" in g)
            lines.append(f"| {_um(d)} | {plan} | {ok} / {len(got)} | {dxm:.4f} | {dxb:.4f} |")
    lines.append("")


def _fig13(lines, res, ds_list, dflt, tally):
    lines += ["## Fig. 13 — screw final ingrowth against compressive stress", "",
              "![Fig. 13](reproduction/fig13.png)", "",
              "σx = 0, σy = −σ, from h_i = 0.02 mm, roller flank. h_f/H at the middle (h_m, the "
              "dissertation's h_f) and at the wall (h_b).", "",
              "| σ (MPa) | " + " | ".join(f"h_m/H, h_b/H (d_s {_um(d)})" for d in ds_list) + " |",
              "|" + "---|" * (1 + len(ds_list))]
    sig = sorted({-r["job"][2] for r in res if r["job"][0] == "screw" and r["job"][3] == 0.02
                  and r["job"][1] == 0.0 and r["job"][4] == "roller" and r["job"][6] == "default"})
    by = {}
    for s in sig:
        cells = []
        for d in ds_list:
            r = _find(res, kind="screw", sx=0.0, sy=-s, h0=0.02, wall="roller", ds=d, plan="default")
            if r is not None and "h_b" in r:
                by[(s, d)] = (r["h_m"] / H_SCREW, r["h_b"] / H_SCREW)
                cells.append(f"{r['h_m'] / H_SCREW:.3f}, {r['h_b'] / H_SCREW:.3f}")
            else:
                cells.append("—")
        lines.append(f"| {s:g} | " + " | ".join(cells) + " |")
    lines.append("")
    verdicts = {}
    for d in ds_list:
        hi = [by[(s, d)][0] for s in sig if s > 23 and (s, d) in by]
        lo = [by[(s, d)][0] for s in sig if s < 10 and (s, d) in by]
        if hi and lo:
            verdicts[d] = (min(hi) >= COMPLETE, max(lo) < COMPLETE, min(hi), max(lo))
    if dflt in verdicts:
        a, b, mh, ml = verdicts[dflt]
        other = ", ".join(f"{_um(d)}: min {v[2]:.3f} / max {v[3]:.3f}" for d, v in verdicts.items() if d != dflt)
        tally.add("§3.4, Fig. 13", "ingrowth almost complete (h_f/H ≥ 0.9) for σ greater than 23 MPa",
                  f"min h_m/H over σ > 23: {mh:.3f} (d_s {_um(dflt)}; {other})", "agrees" if a else "disagrees",
                  "" if a else _flip13(verdicts, 0))
        tally.add("§3.4, Fig. 13", "incomplete final ingrowth (h_f/H < 0.9) for σ less than 10 MPa",
                  f"max h_m/H over σ < 10: {ml:.3f}", "agrees" if b else "disagrees",
                  "" if b else _flip13(verdicts, 1))
    lines += [f"Thresholds tested (the text: \"almost complete if the compressive stress is greater than "
              f"23 MPa, while stresses less than 10 MPa produce incomplete final ingrowth\"): h_m/H ≥ {COMPLETE} "
              f"at every σ > 23 MPa, h_m/H < {COMPLETE} at every σ < 10 MPa. " + "; ".join(
                  f"d_s {_um(d)}: {'yes' if v[0] else 'no'} (min {v[2]:.3f}) / {'yes' if v[1] else 'no'} "
                  f"(max {v[3]:.3f})" for d, v in verdicts.items()), ""]


def _flip13(verdicts, k):
    good = [_um(d) for d, v in verdicts.items() if v[k]]
    return f"holds at d_s {', '.join(good)}" if good else "no d_s of the study"


def _fig14(lines, res, tally):
    a = _find(res, kind="screw", sx=-10.0, sy=-5.0, h0=0.02)
    b = _find(res, kind="screw", sx=-10.0, sy=-5.0, h0=0.48)
    lines += ["## Fig. 14 — screw trajectories, σx = −10, σy = −5 MPa", "",
              "![Fig. 14](reproduction/fig14.png)", ""]
    if a and b and "h_b" in a and "h_b" in b:
        lines += [f"From h_i = 0.02 mm: final h_b {a['h_b']:.4f}, h_m {a['h_m']:.4f} mm ({a['status']}, "
                  f"{a['steps']} steps); from 0.48 mm: h_b {b['h_b']:.4f}, h_m {b['h_m']:.4f} mm "
                  f"({b['status']}, {b['steps']} steps).", ""]
        tally.add("§4.2, Fig. 14", "from 0.02 mm the bone grows in (a); from 0.48 mm it resorbs (b)",
                  f"0.02 → h_b {a['h_b']:.3f}; 0.48 → h_b {b['h_b']:.3f} mm",
                  "agrees" if a["h_b"] > 0.02 and b["h_b"] < 0.48 else "disagrees")


def _shapes(lines, res, tally, ds):
    lines += ["## Figs. 9–11 — slot front shapes", "", "![Figs. 9–11](reproduction/fig9-11_shapes.png)", ""]
    fixed = [_find(res, kind="slot:none", h0=xi, wall="fixed", ds=ds, plan="default") for xi in (0.01, 0.05, 0.1)]
    if all(f is not None and "h_b" in f for f in fixed):
        ok = all(f["h_b"] > f["h_m"] for f in fixed)
        tally.add("§3.2, Fig. 9 / §7.1(a)", "bonded (fixed) wall: bone grows along the wall, the middle resorbs "
                  "(X_b > X_m)", ", ".join(f"{f['h_b'] - f['h_m']:+.4f}" for f in fixed) + " mm (X_b − X_m at X_i "
                  "0.01/0.05/0.1)", "agrees" if ok else "disagrees")
    fr = _find(res, kind="slot:none", h0=0.1, wall="free", ds=ds, plan="default")
    ro = _find(res, kind="slot:none", h0=0.1, wall="roller", ds=ds, plan="default")
    if fr and ro and "h_b" in fr and "h_b" in ro:
        ok = fr["h_m"] > fr["h_b"]
        tally.add("§3.2, Fig. 10 / §7.1(a)", "free (smooth) wall: bone grows in the middle and resorbs along "
                  "the wall (X_m > X_b), the opposite of the fixed wall",
                  f"traction-free X_m − X_b {fr['h_m'] - fr['h_b']:+.4f} mm; roller {ro['h_m'] - ro['h_b']:+.4f} mm",
                  "agrees" if ok else "disagrees",
                  "" if ok else "")
    for corner in ("sharp", "rounded"):
        r = _find(res, kind=f"slot:{corner}", h0=0.1, wall="fixed", ds=ds, plan="default")
        if r and r.get("cavities"):
            import math

            last = r["cavities"][-1][0]
            reach = max(math.dist(p, CORNER) for p in last)
            ok = reach > 0.5 * 0.02
            tally.add("§3.3, Fig. 11", f"{corner} corner: the ¾-circle cavity remodels into an ear-shaped cavity "
                      "that stays open", f"final cavity reaches {reach * 1000:.1f} µm from the corner "
                      "(initial 20 µm)", "agrees" if ok else "disagrees")
    s = _find(res, kind="slot:sharp", h0=0.1, wall="fixed", ds=ds, plan="default")
    rd = _find(res, kind="slot:rounded", h0=0.1, wall="fixed", ds=ds, plan="default")
    if s and rd and "h_b" in s and "h_b" in rd:
        d = max(abs(s["h_b"] - rd["h_b"]), abs(s["h_m"] - rd["h_m"]))
        tally.add("§3.3", "the corner's precise shape (sharp / rounded) does not change the final ingrowth",
                  f"largest abs Δ sharp vs rounded at X_i 0.1: {d:.4f} mm", "agrees" if d <= TOL_MM else "disagrees")
    lines.append("")


def _screw_walls(lines, res, tally):
    rows = []
    for s in (10.0, 15.0, 20.0, 25.0):
        f = _find(res, kind="screw", sx=0.0, sy=-s, h0=0.02, wall="fixed", ds=_default_ds(), plan="default")
        r = _find(res, kind="screw", sx=0.0, sy=-s, h0=0.02, wall="roller", ds=_default_ds(), plan="default")
        if f and r and "h_b" in f and "h_b" in r:
            rows.append((s, f, r))
    if not rows:
        return
    lines += ["## §7.1(b) — screw threads, bonded (HA) vs smooth flank", "",
              f"σx = 0, from h_i = 0.02 mm, d_s {_um(_default_ds())}. The smooth flank is the roller (zero shear, as the "
              "Fig. 8b caption describes a free surface): a traction-free flank leaves the screw cell "
              "without support, so hipstab refuses `wall = \"free\"` for screw and bead.", "",
              "| σy (MPa) | fixed h_b / h_m | roller h_b / h_m |", "|---|---|---|"]
    for s, f, r in rows:
        lines.append(f"| −{s:g} | {f['h_b']:.4f} / {f['h_m']:.4f} | {r['h_b']:.4f} / {r['h_m']:.4f} |")
    ok = all(f["h_m"] <= r["h_m"] + 1e-4 for _, f, r in rows)
    tally.add("§7.1(b)", "less ingrowth into screw threads with an HA-coated (fixed) flank than a smooth (free) one",
              "; ".join(f"σ {s:g}: {f['h_m']:.3f} vs {r['h_m']:.3f}" for s, f, r in rows) + " mm (h_m)",
              "agrees" if ok else "disagrees")
    lines.append("")


def _table5(lines, t5, tally):
    pub = {"A": (15, 10, 20, 11.78, 5, 14.18, 30, 4.202), "B": (20, 10, 20, 11.78, 10, 14.73, 40, 9.204)}
    keys = ("R", "r", "h_i", "w_i", "h_b", "w_b", "h_p", "w_p")
    lines += ["## Table 5 — pseudo 3-D dimensions (mm)", "", "| model | " + " | ".join(keys) + " |",
              "|" + "---|" * 9]
    ok = True
    for v in ("A", "B"):
        ours = [t5[v][k] for k in keys]
        lines.append(f"| {v} (dissertation) | " + " | ".join(f"{x:g}" for x in pub[v]) + " |")
        lines.append(f"| {v} (hipstab) | " + " | ".join(f"{x:.4g}" for x in ours) + " |")
        ok &= all(abs(a - b) <= 0.006 * max(1, abs(b)) for a, b in zip(ours, pub[v]))
    tally.add("§5.4, Table 5", "side-plate dimensions from equal bending stiffness (eqs. 9–20)",
              f"w_b {t5['A']['w_b']:.2f}/{t5['B']['w_b']:.2f}, w_p {t5['A']['w_p']:.3f}/{t5['B']['w_p']:.3f}",
              "agrees" if ok else "disagrees")
    lines.append("")


def _mesh_study(lines, ms, tally):
    """§5.5 (Figs. 22–23): the bonded model A on the dissertation's coarse and finer meshes,
    its Fig. 24 mesh and the shipped one (examples/mesh_study_fig22.py)."""
    if not ms:
        return
    from mesh_study_fig22 import END_MM, compare

    y = ms["coarse"]["medial"]["y"]
    lo, hi = min(y), max(y)
    cols = list(compare(ms["fine"], ms["coarse"], lo, hi))
    lines += ["## §5.5, Figs. 22–23 — the global mesh study", "",
              "Model A with the stem bonded to the bone (as the dissertation's study: no contact), 750 N axial "
              "and 80 N·m at the stem top; the bone's recovered stresses at the interface in its frame (σ_tt "
              "along the stem, σ_nn normal, τ_nt) on the dissertation's coarse (32 bone / 32 stem / 96 plate "
              "elements) and finer (64 / 128 / 192) meshes, its Fig. 24 mesh (our default) and the shipped "
              f"bone-top mesh. Largest |Δσ| against the coarse mesh, MPa: ≥ {END_MM:g} mm from the bone top and "
              "the stem tip / everywhere (from `python examples/mesh_study_fig22.py`).", "",
              "| mesh | nodes | " + " | ".join(c.replace("sigma_", "σ_").replace("tau_", "τ_") for c in cols) + " |",
              "|" + "---|" * (len(cols) + 2)]
    cmp = {}
    for name in ms:
        if name == "coarse":
            continue
        cmp[name] = compare(ms[name], ms["coarse"], lo, hi)
        lines.append(f"| {name} | {ms[name]['nodes']} | "
                     + " | ".join(f"{a:.2f} / {b:.2f}" for a, b in cmp[name].values()) + " |")
    end = {name: max(abs(v) for side in ("medial", "lateral") for c in ("sigma_tt", "sigma_nn", "tau_nt")
                     for v in ms[name][side][c]) for name in ms}
    lines += ["", "Largest |σ| at the interface (at an end) per mesh, MPa: "
              + ", ".join(f"{k} {v:.1f}" for k, v in end.items()) + ".", "",
              "![Figs. 22–23: interface stresses on four meshes](reproduction/fig22_23.png)", ""]
    inner = max(a for a, _ in cmp["fine"].values())
    whole = max(b for _, b in cmp["fine"].values())
    tally.add("§5.5, Figs. 22–23", "coarse and finer meshes give the same interface stresses except at the two "
              "connection discontinuities (bone top, stem tip)",
              f"fine vs coarse ≥ {END_MM:g} mm from the ends: largest |Δσ| {inner:.2f} MPa (σ_tt ≈ ∓10 MPa there)",
              "agrees" if inner <= 4.0 else "disagrees",
              "" if inner <= 4.0 else "no option of the study")
    tally.add("§5.5", "the maximum stresses of the two meshes differ by less than 4 MPa",
              f"fine vs coarse everywhere: {whole:.2f} MPa; the end values grow with refinement "
              f"(largest |σ| coarse {end['coarse']:.1f}, fine {end['fine']:.1f}, shipped "
              f"{end[list(ms)[-1]]:.1f} MPa)", "agrees" if whole < 4.0 else "disagrees",
              "" if whole < 4.0 else "nothing can: the ends are bi-material corners, singular in the elastic "
              "solution, so their nodal values are a function of the mesh; the loop takes interface stresses "
              "5 mm from the ends (`[interface] end_zone_mm`)")


GLOBAL_FINDINGS = (
    ("§6.1", "axisymmetric model: low interface stress, resorption and early mechanical failure in most cases"),
    ("§6.1 beads", "the axisymmetric model fails more easily with beads than with screw threads"),
    ("§6.2 a", "beads and screw threads give similar global remodeling (Model A)"),
    ("§6.2 b", "interference 0.01 vs 0.02 mm: little global difference except the periosteal humps"),
    ("§6.2 c", "too small an initial ingrowth fails within a few steps; 0.15 vs 0.25 (beads), 0.24 vs 0.48 (screws) similar"),
    ("§6.2 d", "stiffer stem: more calcar and lateral-corner resorption, larger hump (steel > titanium > bone)"),
    ("§6.2 e", "axial load 0 vs 100 N does not change the remodeling (bending dominates)"),
    ("§6.2 f", "full coating: more interface resorption than 38% coating; periosteal patterns alike"),
    ("§6.3 a", "with the abductor, beads and screws give similar resorption patterns while the interface holds"),
    ("§6.3 b", "the developed friction is higher for screw threads than for beads"),
    ("§6.3 c", "full coating: more interface resorption than partial coating (Model B)"),
    ("§6.4 a", "the axisymmetric model is not appropriate (no bending: early failure)"),
    ("§6.4 b", "Model A gives clinically consistent proximal remodeling"),
    ("§6.4 c", "Model B is consistent even in the greater trochanter"),
    ("§6.4 d", "comparison with clinical observation only qualitative"),
    ("§7.2 a", "calcar resorption in all cases, more with a stiffer stem"),
    ("§7.2 b", "interface resorption medially and laterally in all cases, more with more coating"),
    ("§7.2 c", "periosteal humps at the stem tip; more interference: larger medial, smaller lateral hump"),
    ("§7.2 d", "uniform initial ingrowth/interference is not needed for these results"),
    ("§7.2 e", "trochanter resorbs without the abductor, not with it"),
)


NOT_ASSESSED = {
    "§6.4 d": "a statement about the comparison with clinical data, not a computed result",
}


def _trochanter(lines, tro, tally):
    if not tro:
        return {}
    lines += ["## Model B trochanter: options at the first analysis", "",
              "Side-plate variant B, coarse mesh, Table 8 case 1 loads (P1 3150 N, M1 180 N·m, P2 2100 N), "
              "δ0 0.015 mm, f_eff 1: stimulus on the trochanter block's periosteal nodes (its lower edge "
              "and lateral side, x > R) before any remodeling. Resorbing: S < S0−; depositing: S > S0+. "
              "This is the starting point of the loop, not its outcome.", "",
              "| option | nodes | resorbing | depositing | median S (µε) |", "|---|---|---|---|---|"]
    for name, v in tro.items():
        lines.append(f"| {name} | {v['nodes']} | {v['resorbing']} | {v['depositing']} | {v['median'] * 1e6:.0f} |")
    lines.append("")
    ship = next(iter(tro.values()))
    best = min(tro.items(), key=lambda kv: kv[1]["resorbing"] / max(1, kv[1]["nodes"]))
    none = [k for k, v in tro.items() if v["resorbing"] == 0]
    return {"§7.2 e": dict(
        number=f"with the abductor, {ship['resorbing']} of {ship['nodes']} trochanter nodes start below S0− "
               f"(shipped block and load; first analysis only)",
        verdict="agrees" if ship["resorbing"] == 0 else "disagrees",
        flip=("no resorbing node with: " + ", ".join(none)) if none else
             f"no option removes it; fewest with {best[0]}: {best[1]['resorbing']} of {best[1]['nodes']}")}


def _loop(lines, loop) -> dict:
    """The §6.2–6.4 / §7.2 comparisons of examples/reproduce_loop.py (shipped cases, equal
    remodeling time); returns their verdicts for the tally."""
    if not loop:
        return {}
    c = loop["criteria"]
    lines += ["## Global loop at equal remodeling time (the 26 shipped cases)", "",
              f"From `python examples/reproduce_loop.py` ({loop['created']}): every case of Tables 6–8 "
              "at its shipped settings (resolved bone-top meshes, 1 MPa databases) and three variants of them "
              "(t6c1b: Table 6 case 1 with beads, `cases/examples/table6_case1_beads.toml`; t7c1n, t7c6n: "
              "Table 7 cases 1 and 6 with non-uniform initial ingrowth and interference, "
              "`cases/examples/nonuniform_screws.toml`, `nonuniform_beads.toml`), each comparison at "
              "the earliest stop time of the cases it compares (tNcK: Table N case K). *Similar*: every resorption metric within "
              f"{c['similar_rel']:.0%} of the larger value or within {c['floor']['calcar']} mm² / "
              f"{c['floor']['iface_med']} mm² (interface resorption: the ingrowth lost, "
              "∫ max(0, h_init − h) ds, the dissertation's quantity). Claims about all cases judge each case at its own stop. "
              "A disagreement is re-run with each option of issue 12 (τ_cap none, the resorption "
              "interference rule, sampling depth d_s 1.25 and 5 µm with their own databases) on all its "
              "cases, the trochanter (§6.4 c) with the trochanter options on Table 8 case 1; its last "
              "column says which flips it, and what the shipped runs show behind it. A run that fails "
              "mechanically does not flip anything: the dissertation's runs of these cases do not fail.", "",
              "| case | status | iterations | stop t |", "|---|---|---|---|"]
    for name, r in loop["runs"].items():
        lines.append(f"| {name} | {r['status']} | {r['iterations']} | {r['time']:.0f} |")
    lines += ["", "| where | cases | t | calcar mm² | lateral corner mm² | interface resorption mm² (med / lat) "
              "| hump mm (med / lat) | mean f_eff | holds |", "|---|---|---|---|---|---|---|---|---|"]
    for row in loop["comparisons"]:
        vals = [row["values"][n] for n in row["cases"]]
        one = lambda fmt, *keys: " ; ".join(" / ".join(fmt.format(v[k]) for k in keys) for v in vals)  # noqa: E731
        cells = [row["ref"], " vs ".join(row["cases"]), f"{row['time']:.0f}", one("{:.3f}", "calcar"),
                 one("{:.3f}", "corner"), one("{:.2f}", "iface_med", "iface_lat"),
                 one("{:.4f}", "hump_med", "hump_lat"), one("{:.2f}", "f_eff"), "yes" if row["holds"] else "no"]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    figs = loop.get("figures", {})
    if "loop_interface" in figs:
        lines += ["The interface resorption (the ingrowth lost, medial + lateral) over time, shipped "
                  "and with each option that has a run (an option's line ends where its run stops):", "",
                  f"![interface resorption against remodeling time](reproduction/{figs['loop_interface']})", ""]
    if "loop_trochanter" in figs:
        lines += ["§6.4 c: the normal move of Table 8 case 1's trochanter block surface at the stop, shipped and "
                  "with each trochanter option:", "",
                  f"![trochanter block surface moves](reproduction/{figs['loop_trochanter']})", ""]

    def flip(v):
        parts = [v["flip"]] if v.get("flip") else ["no sensitivity run"]
        return "; ".join(parts + ([f"the shipped runs show: {v['cause']}"] if v.get("cause") else []))

    return {ref: dict(number=v["number"], verdict=v["verdict"], flip=flip(v) if v["verdict"] != "agrees" else "")
            for ref, v in loop["verdicts"].items()}


def _global(lines, g, tally, extra=None):
    done = {}
    if g:  # the older coarse-settings axisymmetric study (reproduce_global.py), when run
        lines += ["## Axisymmetric cases at coarse settings (§6.1)", "",
                  g.get("note", ""), "", "| case | status | iterations | reason | load capacity kN (initial → last) |",
                  "|---|---|---|---|---|"]
        for name, s in g["runs"].items():
            cap = s.get("capacity_kN") or ["", ""]
            lines.append(f"| {name} | {s['status']} | {s['iterations']} | {s.get('reason', '')} | "
                         f"{cap[0]} → {cap[1]} |")
        lines.append("")
        done = g.get("verdicts", {})
    done = {**done, **(extra or {})}
    for ref, finding in GLOBAL_FINDINGS:
        if ref in done:
            v = done[ref]
            tally.add(ref, finding, v["number"], v["verdict"], v.get("flip", ""))
        else:
            tally.add(ref, finding, NOT_ASSESSED.get(ref, "not re-run here (`examples/reproduce_loop.py` "
                                                          "fills the global-loop rows)"), "not assessed")


OPTIONS = """## Options for the choices the dissertation leaves open

Each is a case or CLI option; the shipped default is stated, and the ones that change local
results are part of the database identity (a database built otherwise is refused or rebuilt).

| option | values (default first) | where | in the database identity |
|---|---|---|---|
| `[remodeling] sampling_depth_mm` | 0.0025 (this study; was 0.005), any > 0 | local stimulus sampling depth d_s | yes (`sampling_depth_mm`, `settings`) |
| segment `wall` | roller, fixed, free (traction-free; slot only — a free screw or bead flank leaves the cell unsupported) | local wall condition | yes (`wall`) |
| `[interface] tau_cap_MPa` | 50.0, any > 0, "none" (uncapped) | S_max cap in the loop | no (global only) |
| `[interface] interference_rule` | constant (δ0 until detachment), resorption (δ = max(0, δ0 − max(0, h_init − h))), until_resorbed (δ0 until h < h_min, then 0) | interference of attached sites per iteration | no (global only) |
| `[global.params]` of `global_sideplate` | `trochanter_width` 15, `trochanter_height` 40 mm, `trochanter_taper` 0 (fraction of width lost toward the block's lower edge), `abductor_spread` point / top (uniform traction), `abductor_medial_ratio` 0 (Table 4: 0.653) | Model B geometry and abductor load | no (global only) |

The global-loop effects of these options are measured below ("Global loop at equal remodeling
time"): every comparison that does not hold is re-run with τ_cap "none", the resorption
interference rule and the sampling depths d_s 1.25 and 5 µm (their own databases), the
trochanter with the trochanter options, all at the shipped settings.
"""


def render(data, rows, ds_list):
    res = data["results"]
    dflt = _default_ds()
    step = next((r["job"][7] for r in res if r["job"][0].startswith("slot")), 0.002)
    tally = Tally()
    lines = ["# Reproducing the dissertation, result by result", "",
             f"Generated by `python examples/reproduce.py{' --quick' if data.get('quick') else ''}` on "
             f"{data.get('created', '?')} ({len(res)} local simulations; the last computing pass took "
             f"{data.get('seconds', 0):.0f} s on "
             "the shared 2-core machine). Do not edit by hand: change the code or the script and "
             "regenerate. Default sampling depth d_s = " + _um(dflt) + " (`[remodeling] sampling_depth_mm`). "
             "The loop-outcome convergence and equal-time tables are in [convergence.md](convergence.md).", ""]
    if data.get("quick"):
        lines += ["**Quick mode**: coarser movement limit and fewer stresses and sampling depths; numbers "
                  "are indicative only.", ""]
    summary_at = len(lines)
    lines += OPTIONS.splitlines() + [""]
    _table1(lines, res, rows, ds_list, dflt, tally, step)
    _ds_study(lines, res, ds_list, rows)
    _fig13(lines, res, ds_list, dflt, tally)
    _fig14(lines, res, tally)
    _shapes(lines, res, tally, dflt)
    _screw_walls(lines, res, tally)
    _table5(lines, data["table5"], tally)
    _mesh_study(lines, data.get("mesh_study"), tally)
    extra = _trochanter(lines, data.get("trochanter"), tally)
    extra.update(_loop(lines, data.get("loop")))
    _global(lines, data.get("global"), tally, extra)
    lines += ["## Every observation: dissertation vs hipstab", "",
              "| where | the dissertation finds (our words) | hipstab | verdict | what flips a disagreement |",
              "|---|---|---|---|---|"]
    for ref, finding, number, verdict, flip in tally.rows:
        lines.append(f"| {ref} | {finding} | {number} | {verdict} | {flip} |")
    lines.append("")
    c = tally.counts()
    summary = ["## Tally", "", ", ".join(f"**{k}**: {v}" for k, v in sorted(c.items())) + ".", ""]
    dis = [r for r in tally.rows if r[3] == "disagrees"]
    if dis:
        summary += ["Every disagreement, and which option of the study flips it:", ""]
        summary += [f"- {ref} — {finding}: hipstab {number}. Flips: {flip or '—'}"
                    for ref, finding, number, _, flip in dis] + [""]
    lines[summary_at:summary_at] = summary
    return "\n".join(lines) + "\n"
