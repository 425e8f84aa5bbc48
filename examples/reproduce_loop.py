"""The dissertation's global-loop observations (§6.1–6.4, §7.2) at equal remodeling time,
from the 26 shipped cases at their shipped settings.

    python examples/reproduce_loop.py [--runs runs/cases] [--jobs 2] [--no-sensitivity] [--options ...]
                                      [--out docs/reproduction/loop.json]

Runs each case of cases/table6..8 that has no finished run in ``--runs`` (as
``examples/run_dissertation_cases.py --out RUNS`` does: shipped mesh, databases and iteration
limit), then compares the cases each observation names. A comparison is made at the earliest
stop time of the cases it compares (runs stop at different times: the movement limits set
Δt), with :func:`hipstab.feedback.outputs.summary.outcomes_at`. The JSON is what
``examples/reproduce.py`` renders into docs/reproduction.md. Each comparison that does not
hold is re-run with each option of issue 12 (:data:`OPTIONS`: τ_cap "none", the "resorption"
interference rule, sampling depths d_s 1.25 and 5 µm beside the shipped 2.5) applied to all its
cases, into ``RUNS/<option>/``, and the report says which option flips it. §6.4 c (the
trochanter over a run) is judged on Model B's runs and re-run on Table 8 case 1 with the
trochanter options (:data:`TROCHANTER_OPTIONS`); §7.2 d compares Table 7 cases 1 and 6 with
their non-uniform variants (:data:`EXTRA_CASES`).

Criteria, stated here because the dissertation's words are qualitative:

- *similar*: every resorption metric (calcar and lateral-corner areas, resorbed interface
  length medial and lateral) differs by at most :data:`SIMILAR_REL` of the larger value, or
  by at most the floor :data:`FLOOR` (0.1 mm², 2 mm) for small values;
- *more*: strictly larger at the common time.
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIMILAR_REL = 0.25
"""Largest relative difference (of the larger value) of a metric called similar."""
FLOOR = {"calcar": 0.1, "corner": 0.1, "iface_med": 0.2, "iface_lat": 0.2}
"""Absolute differences (mm²) below which two values count as similar whatever their ratio."""
RESORPTION = tuple(FLOOR)
LABEL = {"calcar": "calcar", "corner": "lateral corner", "iface_med": "interface resorption medial",
         "iface_lat": "interface resorption lateral"}
"""The interface's resorption is the dissertation's (§7.2 b, d; Fig. 14b): the ingrowth lost,
``interface_resorption_area_<side>_mm2`` (mm²), not the detached length."""

# (ref, kind, groups, note): the cases each observation compares, as table/case names.
COMPARISONS = (
    ("§6.2 a", "similar", [("t7c1", "t7c6"), ("t7c2", "t7c8")], "screws vs beads, Model A (100 % and 38 % coated)"),
    ("§6.2 b", "similar", [("t7c1", "t7c4"), ("t7c6", "t7c12"), ("t7c8", "t7c10")], "interference 0.01 vs 0.02 mm"),
    ("§6.2 c", "similar", [("t7c8", "t7c11"), ("t7c2", "t7c3")], "initial ingrowth 0.25 vs 0.15 (beads), 0.48 vs 0.24 mm (screws)"),
    ("§6.2 d", "stiffer", [("t7c5", "t7c6", "t7c7")], "steel, titanium, bone stem"),
    ("§6.2 e", "similar", [("t7c6", "t7c9")], "axial load 0 vs 100 N"),
    ("§6.2 f", "coating", [("t7c6", "t7c8"), ("t7c1", "t7c2")], "100 % vs 38 % coated, Model A"),
    ("§6.3 a", "similar", [("t8c1", "t8c4"), ("t8c3", "t8c5")], "screws vs beads, Model B"),
    ("§6.3 b", "friction", [("t8c1", "t8c4"), ("t8c3", "t8c5")], "screws vs beads, Model B"),
    ("§6.3 c", "coating", [("t8c1", "t8c3"), ("t8c4", "t8c5")], "100 % vs 38 % coated, Model B"),
    ("§7.2 c", "humps", [("t7c1", "t7c4"), ("t7c6", "t7c12"), ("t7c8", "t7c10")], "interference 0.01 vs 0.02 mm"),
    ("§7.2 d", "similar", [("t7c1", "t7c1n"), ("t7c6", "t7c6n")],
     "uniform vs non-uniform initial ingrowth and interference (screws 0.36 / 0.48 mm, beads 0.15 / 0.25 mm "
     "over the proximal / distal half, δ0 0.005 → 0.015 mm)"),
)
EXTRA_CASES = {"t6c1b": "examples/table6_case1_beads.toml",
               "t7c1n": "examples/nonuniform_screws.toml", "t7c6n": "examples/nonuniform_beads.toml"}
"""Cases that are not the dissertation's, under cases/: Table 6 case 1 with beads (§6.1), and
Table 7 cases 1 and 6 with non-uniform initial ingrowth and interference (§7.2 d)."""
AXISYM = ("t6c1", "t6c2", "t6c3")
OPTIONS = {  # the choices of issue 12 a disagreement may depend on (case-file overrides)
    "interference resorption": {"interface.interference_rule": "resorption"},
    "tau_cap none": {"interface.tau_cap_MPa": "none"},
    "d_s 1.25 µm": {"remodeling.sampling_depth_mm": 0.00125},
    "d_s 5 µm": {"remodeling.sampling_depth_mm": 0.005},
}
"""Each disagreeing comparison is re-run with each option applied to all of its cases
(``--options`` chooses; τ_cap none costs ≈ 12 s per Model A iteration: its interlocked
sites send most peak states to the reference solver; a sampling depth d_s other than the
shipped 2.5 µm needs its own screw and bead databases, ≈ 4 min to build on 2 cores)."""
TROCHANTER_OPTIONS = {  # Model B's trochanter choices (global params), run on Table 8 case 1
    "taper 0.5": {"global.params.trochanter_taper": 0.5},
    "8 × 20 block": {"global.params.trochanter_width": 8.0, "global.params.trochanter_height": 20.0},
    "taper 0.5 + spread + medial": {"global.params.trochanter_taper": 0.5, "global.params.abductor_spread": "top",
                                    "global.params.abductor_medial_ratio": 0.653},
}
"""§6.4 c is re-run on Table 8 case 1 with each (the block and the abductor's application are
this code's idealisation: the dissertation gives neither)."""
MODEL_A = tuple(f"t7c{k}" for k in range(1, 14))
MODEL_B = tuple(f"t8c{k}" for k in range(1, 6))


def case_path(name: str) -> Path:
    if name in EXTRA_CASES:
        return ROOT / "cases" / EXTRA_CASES[name]
    table, case = name[1], name.split("c")[1]
    return ROOT / "cases" / f"table{table}" / f"case{case}.toml"


def run_dir(runs: Path, name: str) -> Path:
    p = case_path(name)
    return runs / p.parent.name / p.stem


def _slug(option: str) -> str:
    return option.replace(" × ", "x").replace(" + ", "+").replace(" ", "_").replace("µ", "u")


def _run(args):
    name, runs, option = args
    import shutil

    import hipstab
    from hipstab.feedback.run import run

    out = run_dir(Path(runs) / _slug(option) if option else Path(runs), name)
    if out.exists():  # a killed run: start it again
        shutil.rmtree(out)
    t0 = time.perf_counter()
    # an option's run only needs its outline and sites: no load-capacity bisections (a failed
    # run's last one alone took 12 of Table 7 case 1's 12.5 minutes with the resorption rule)
    over = {**{**OPTIONS, **TROCHANTER_OPTIONS}[option], "run.capacity_every": -1} if option else {}
    summary = run(hipstab.load_case(case_path(name), over), out, quiet=True, file=str(case_path(name)))
    summary["wall_s"] = time.perf_counter() - t0
    (out / "summary_with_wall.json").write_text(json.dumps(summary))
    return name, option


def ensure_runs(runs: Path, names, jobs: int, option: str = "") -> None:
    base = runs / _slug(option) if option else runs
    todo = [n for n in names if not (run_dir(base, n) / "summary_with_wall.json").exists()]
    if not todo:
        return
    what = f"with {option}" if option else "shipped"
    print(f"running {len(todo)} cases ({what}) into {base} ({jobs} jobs)", flush=True)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for name, _ in pool.map(_run, [(n, str(runs), option) for n in todo]):
            print(f"  {name} done", flush=True)


def _values(row: dict) -> dict:
    return {"calcar": row["calcar_resorption_mm2"], "corner": row["lateral_corner_resorption_mm2"],
            "iface_med": row["interface_resorption_area_medial_mm2"],
            "iface_lat": row["interface_resorption_area_lateral_mm2"],
            "hump_med": row["periosteal_hump_mm"].get("medial", 0.0),
            "hump_lat": row["periosteal_hump_mm"].get("lateral", 0.0),
            "f_eff": sum(row["f_eff_mean"].values()) / max(1, len(row["f_eff_mean"])),
            "detached": sum(row["sites_detached"].values())}


@functools.lru_cache(maxsize=None)
def _loaded(out: Path):
    from hipstab.feedback.outputs.summary import Outcomes

    return Outcomes(out)


@functools.lru_cache(maxsize=None)
def outcome(runs: Path, name: str, t: float) -> dict:
    """The :func:`_values` of run ``name`` at remodeling time t (each run loaded once)."""
    return _values(_loaded(run_dir(runs, name)).at([t])[0])


def at_common_time(runs: Path, names, stops: dict) -> tuple[float, dict]:
    """(t, {name: values}) at the earliest stop time of ``names``."""
    t = min(stops[n] for n in names)
    return t, {n: outcome(runs, n, t) for n in names}


def similar(a: float, b: float, key: str) -> bool:
    return abs(a - b) <= max(SIMILAR_REL * max(abs(a), abs(b)), FLOOR[key])


def _fmt(v: dict, keys) -> str:
    return ", ".join(f"{k} {v[k]:.3g}" for k in keys)


def cause(kind: str, vals: dict, group) -> str:
    """What the numbers show behind a comparison that does not hold (no sensitivity run)."""
    v = [vals[n] for n in group]
    det = ", ".join(f"{n} {x['detached']}" for n, x in zip(group, v))
    if kind in ("similar", "coating"):
        off = [k for k in RESORPTION if not similar(v[0][k], v[-1][k], k)]
        if set(off) <= {"iface_med", "iface_lat"}:
            return ("interface resorption (ingrowth lost, mm²): " + ", ".join(
                f"{n} {x['iface_med']:.2f}/{x['iface_lat']:.2f}" for n, x in zip(group, v))
                + f"; detached sites: {det}")
        return "differ in " + ", ".join(LABEL[k] for k in off)
    if kind == "humps":
        return (f"hump sizes (medial/lateral, mm): " + ", ".join(
            f"{n} {x['hump_med']:.4f}/{x['hump_lat']:.4f}" for n, x in zip(group, v)))
    return ""


def verdict(kind: str, t: float, vals: dict, group) -> tuple[bool, str]:
    """(holds?, numbers) of one comparison at time t."""
    v = [vals[n] for n in group]
    names = " vs ".join(group)
    if kind == "similar":
        bad = [f"{LABEL[k]} {v[0][k]:.2f} vs {v[1][k]:.2f}" for k in RESORPTION if not similar(v[0][k], v[1][k], k)]
        nums = "; ".join(f"{n}: {_fmt(x, RESORPTION)}" for n, x in zip(group, v))
        return not bad, f"{names} at t {t:.0f}: {nums}" + (f" — differ: {', '.join(bad)}" if bad else "")
    if kind == "stiffer":
        ok = all(v[0][k] > v[1][k] > v[2][k] for k in ("calcar", "corner"))
        hump = v[0]["hump_med"] + v[0]["hump_lat"] >= v[1]["hump_med"] + v[1]["hump_lat"] >= v[2]["hump_med"] + v[2]["hump_lat"]
        nums = "; ".join(f"{n}: {_fmt(x, ('calcar', 'corner', 'hump_med', 'hump_lat'))}" for n, x in zip(group, v))
        return ok, f"{names} at t {t:.0f}: {nums} (humps in that order: {'yes' if hump else 'no'})"
    if kind == "coating":
        full, part = (x["iface_med"] + x["iface_lat"] for x in v)
        return full > part, (f"{names} at t {t:.0f}: interface resorbed (med + lat) {full:.1f} vs {part:.1f} mm; "
                             f"humps {v[0]['hump_med']:.3f}/{v[0]['hump_lat']:.3f} vs "
                             f"{v[1]['hump_med']:.3f}/{v[1]['hump_lat']:.3f} mm")
    if kind == "friction":
        return v[0]["f_eff"] > v[1]["f_eff"], (f"{names} at t {t:.0f}: mean developed f_eff "
                                               f"{v[0]['f_eff']:.2f} vs {v[1]['f_eff']:.2f}")
    if kind == "humps":
        ok = v[1]["hump_med"] > v[0]["hump_med"] and v[1]["hump_lat"] < v[0]["hump_lat"]
        return ok, (f"{names} at t {t:.0f}: medial hump {v[0]['hump_med']:.4f} → {v[1]['hump_med']:.4f}, "
                    f"lateral {v[0]['hump_lat']:.4f} → {v[1]['hump_lat']:.4f} mm")
    raise ValueError(kind)


@functools.lru_cache(maxsize=None)
def trochanter(runs: Path, name: str, t: float) -> tuple[float, float]:
    """(resorbed, deposited) area in mm² of the trochanter block's periosteal surface of run
    ``name`` at remodeling time t (linear in time between committed rows): the lateral
    periosteal nodes lateral of the cortex (x > R), its lower edge and lateral side."""
    from hipstab.feedback.metrics import surface_change

    run = _loaded(run_dir(runs, name))
    p0, now = run.pos0["periosteal_lateral"], run.surfaces_at(t)["periosteal_lateral"]
    block = p0[:, 0] > p0[:, 0].min() + 1e-6
    return surface_change(p0[block], now[block], run.geometry0.surfaces["periosteal_lateral"].normals[block])


def trochanter_verdict(runs: Path, stops: dict, jobs: int, sensitivity_on: bool) -> dict:
    """§6.4 c: no trochanter resorption (at most the area floor) in every Model B run at its
    stop; otherwise Table 8 case 1 re-run with each of :data:`TROCHANTER_OPTIONS`, each
    compared with the shipped run at their common time."""
    floor = FLOOR["calcar"]
    tro = {n: trochanter(runs, n, stops[n]) for n in MODEL_B}
    bad = [n for n, (r, _) in tro.items() if r > floor]
    number = ("trochanter block (lateral periosteal surface x > R) resorbed / deposited at each run's stop: "
              + ", ".join(f"{n} {r:.2f} / {d:.2f} mm² (t {stops[n]:.0f})" for n, (r, d) in tro.items()))
    flips = []
    if bad and sensitivity_on:
        for option in TROCHANTER_OPTIONS:
            ensure_runs(runs, ["t8c1"], jobs, option)
            base = runs / _slug(option)
            end = json.loads((run_dir(base, "t8c1") / "summary_with_wall.json").read_text())
            if end["status"] == "failure":
                flips.append(f"{option}: does not flip it ({_fails('t8c1', end)})")
                continue
            t = min(end["time"], stops["t8c1"])
            r, d = trochanter(base, "t8c1", t)
            r0, _ = trochanter(runs, "t8c1", t)
            flips.append(f"{option}: {'flips it' if r <= floor else 'does not flip it'} (t8c1 at t {t:.0f}: "
                         f"resorbed {r:.2f} mm², shipped {r0:.2f}; deposited {d:.2f})")
    return dict(number=number, verdict="disagrees" if bad else "agrees",
                cause=(f"the block's lower lateral side resorbs in {', '.join(bad)}" if bad else ""),
                flip="; ".join(flips))


def _end(runs: Path, name: str, option: str = "") -> dict:
    base = runs / _slug(option) if option else runs
    return json.loads((run_dir(base, name) / "summary_with_wall.json").read_text())


def _kind(s: dict) -> str:
    """" (contact non-convergence)" for a failure that is the solvers' (no equilibrium found,
    none shown missing), "" for a mechanical one (friction capacity or max_slip exceeded)."""
    return " (contact non-convergence)" if s["status"] == "failure" and "converge" in s.get("reason", "") else ""


def _how(s: dict) -> str:
    return f"{s['status']} at t {s['time']:.0f} ({s['iterations']} iterations){_kind(s)}"


def _fails(name: str, s: dict) -> str:
    return f"{name} fails at t {s['time']:.0f}{_kind(s)}"


def _mechanical(s: dict) -> bool:
    """A mechanical failure of the interface (friction capacity or max_slip exceeded), not a
    contact non-convergence."""
    return s["status"] == "failure" and not _kind(s)


def _fails_sooner(bead: dict, screw: dict) -> bool:
    return _mechanical(bead) and (not _mechanical(screw) or bead["time"] < screw["time"])


def axisym_verdicts(runs: Path, jobs: int, options) -> dict:
    """§6.1 / §6.4 a: the axisymmetric cases (Table 6 at shipped settings) fail mechanically
    in most cases (at least 2 of 3; a contact non-convergence is not a mechanical failure);
    §6.1 beads: the bead variant of case 1 fails mechanically sooner than case 1. A verdict that does not hold is re-run with each of ``options`` on its cases; an
    option flips it when the runs then fail as the dissertation says."""
    ends = {n: _end(runs, n) for n in AXISYM + ("t6c1b",)}
    fails = [n for n in AXISYM if _mechanical(ends[n])]
    ok = len(fails) >= 2
    flips, bead_flips = [], []
    lam = lambda s: s.get("metrics", {}).get("load_capacity_factor", {})  # noqa: E731
    easier = _fails_sooner(ends["t6c1b"], ends["t6c1"])
    for option in options if not (ok and easier) else ():
        names = (AXISYM if not ok else ()) + (("t6c1", "t6c1b") if not easier else ())
        ensure_runs(runs, sorted(set(names), key=_key), jobs, option)
        e = {n: _end(runs, n, option) for n in set(names)}
        if not ok:
            nf = sum(_mechanical(e[n]) for n in AXISYM)
            a_runs = [d for d in (run_dir(runs / _slug(option), n) for n in MODEL_A)
                      if (d / "summary_with_wall.json").exists()]
            a_ends = [json.loads((d / "summary_with_wall.json").read_text()) for d in a_runs]
            a_fail = sum(map(_mechanical, a_ends))
            a_nc = sum(1 for e in a_ends if e["status"] == "failure" and _kind(e))
            catch = (f"; but with it, of the {len(a_runs)} Model A runs made, {a_fail} fail mechanically and "
                     f"{a_nc} end in a contact non-convergence (t {min(e['time'] for e in a_ends if e['status'] == 'failure'):.0f}"
                     f"–{max(e['time'] for e in a_ends if e['status'] == 'failure'):.0f}), where the dissertation's "
                     "Model A runs go on" if nf >= 2 and (a_fail or a_nc) else "")
            flips.append(f"{option}: {'flips it' if nf >= 2 else 'does not flip it'} ("
                         + ", ".join(f"{n} {_how(e[n])}" for n in AXISYM) + catch + ")")
        if not easier:
            b = _fails_sooner(e["t6c1b"], e["t6c1"])
            bead_flips.append(f"{option}: {'flips it' if b else 'does not flip it'} (beads {_how(e['t6c1b'])}, "
                              f"screws {_how(e['t6c1'])})")
    v61 = dict(number=f"shipped settings: {len(fails)} of 3 fail mechanically — "
                      + ", ".join(f"{n} {_how(ends[n])}" for n in AXISYM),
               verdict="agrees" if ok else "disagrees", flip="; ".join(flips),
               cause="" if ok else "every run stops by mesh distortion with the interface attached")
    b, s = ends["t6c1b"], ends["t6c1"]
    cap = lambda x: f"λ* {lam(x).get('initial') or 0:.1f} → {lam(x).get('last') or 0:.1f}"  # noqa: E731
    vb = dict(number=f"beads (t6c1b) {_how(b)}, {cap(b)}; screws (t6c1) {_how(s)}, {cap(s)}",
              verdict="agrees" if easier else "disagrees", flip="; ".join(bead_flips), cause="")
    return {"§6.1": v61, "§6.4 a": dict(v61), "§6.1 beads": vb}


def every_case(runs: Path, names, stops, keys, label) -> tuple[bool, str]:
    """Whether every case of ``names`` shows ``keys`` > 0 at its own stop (each case is
    judged by itself, as each of the dissertation's figures shows one case at its stop)."""
    none = [n for n in names if not all(outcome(runs, n, stops[n])[k] > 0 for k in keys)]
    return not none, (f"{label} at each run's stop: {len(names) - len(none)} of {len(names)} cases"
                      + (f"; not in {', '.join(none)}" if none else ""))


def sensitivity(runs: Path, kind: str, groups, jobs: int, options) -> str:
    """Which option of :data:`OPTIONS` makes every comparison of ``groups`` hold (each group
    at its own earliest stop time under that option). A group with a run that fails
    mechanically does not count as flipped: the dissertation's runs of these cases do not
    fail, so the option replaces one disagreement by another."""
    out = []
    for option in options:
        names = sorted({n for g in groups for n in g}, key=_key)
        ensure_runs(runs, names, jobs, option)
        base = runs / _slug(option)
        ends = {n: json.loads((run_dir(base, n) / "summary_with_wall.json").read_text()) for n in names}
        stops = {n: e["time"] for n, e in ends.items()}
        results = []
        for g in groups:
            t, vals = at_common_time(base, g, stops)
            failed = [n for n in g if ends[n]["status"] == "failure"]
            if failed:  # the dissertation's runs of these cases do not fail: nothing to compare
                results.append((False, f"{' vs '.join(g)}: " + ", ".join(_fails(n, ends[n]) for n in failed)))
            else:
                ok = verdict(kind, t, vals, g)[0]
                results.append((ok, f"{' vs '.join(g)} at t {t:.0f} {'holds' if ok else 'does not hold'}"))
        held = sum(ok for ok, _ in results)
        out.append(f"{option}: {'flips it' if held == len(groups) else 'does not flip it'} "
                   f"({'; '.join(text for _, text in results)})")
    return "; ".join(out)


def _key(name: str) -> tuple[int, int, str]:
    table, case = name[1:].split("c")
    return int(table), int(case.rstrip("bn")), case


def study(runs: Path, jobs: int = 1, options=()) -> dict:
    """Verdicts of every comparison; the disagreeing ones re-run with each of ``options``
    (names of :data:`OPTIONS`; missing runs made with ``jobs`` workers)."""
    names = sorted({n for _, _, groups, _ in COMPARISONS for g in groups for n in g} | set(MODEL_A) | set(MODEL_B)
                   | set(AXISYM) | set(EXTRA_CASES), key=_key)
    summaries = {n: json.loads((run_dir(runs, n) / "summary_with_wall.json").read_text()) for n in names}
    stops = {n: s["time"] for n, s in summaries.items()}
    verdicts, rows = {}, []
    for ref, kind, groups, note in COMPARISONS:
        parts = []
        for g in groups:
            t, vals = at_common_time(runs, g, stops)
            ok, text = verdict(kind, t, vals, g)
            parts.append((ok, text, "" if ok else f"{' vs '.join(g)}: {cause(kind, vals, g)}"))
            rows.append(dict(ref=ref, kind=kind, cases=list(g), time=t, values=vals, holds=ok))
        held = sum(ok for ok, _, _ in parts)
        failing = [g for g, (ok, _, _) in zip(groups, parts) if not ok]
        verdicts[ref] = dict(number=f"{note}: {held} of {len(parts)} hold — " + " | ".join(t for _, t, _ in parts),
                             verdict="agrees" if held == len(parts) else "disagrees",
                             cause="; ".join(w for _, _, w in parts if w and not w.endswith(": ")),
                             flip=sensitivity(runs, kind, failing, jobs, options) if failing and options else "")
    ok_a, text_a = every_case(runs, MODEL_A, stops, ("calcar",), "calcar resorption, Model A")
    ok_b, text_b = every_case(runs, MODEL_B, stops, ("calcar",), "Model B")
    d = verdicts["§6.2 d"]
    verdicts["§7.2 a"] = dict(number=f"{text_a}; {text_b}; stiffer stem: {d['verdict']} (§6.2 d)",
                              verdict="agrees" if ok_a and ok_b and d["verdict"] == "agrees" else "disagrees",
                              cause=d["cause"], flip=d.get("flip", ""))
    ok_ia, text_ia = every_case(runs, MODEL_A, stops, ("iface_med", "iface_lat"),
                                "interface resorption medial and lateral, Model A")
    ok_ib, text_ib = every_case(runs, MODEL_B, stops, ("iface_med", "iface_lat"), "Model B")
    coat = [verdicts[r]["verdict"] for r in ("§6.2 f", "§6.3 c")]
    missing = [n for n in MODEL_A + MODEL_B
               if min(outcome(runs, n, stops[n])[k] for k in ("iface_med", "iface_lat")) <= FLOOR["iface_med"]]
    verdicts["§7.2 b"] = dict(number=f"{text_ia}; {text_ib}; more with more coating: §6.2 f {coat[0]}, §6.3 c {coat[1]}",
                              verdict="agrees" if ok_ia and ok_ib and coat == ["agrees"] * 2 else "disagrees",
                              cause=(f"no interface resorption (ingrowth lost ≤ {FLOOR['iface_med']} mm² on a "
                                     f"side) by the stop in {', '.join(missing)}") if missing else "",
                              flip="; ".join(f"{r}: {verdicts[r]['flip']}" for r in ("§6.2 f", "§6.3 c")
                                             if verdicts[r].get("flip")))
    verdicts["§6.4 c"] = trochanter_verdict(runs, stops, jobs, bool(options))
    verdicts.update(axisym_verdicts(runs, jobs, options))
    verdicts["§6.4 b"] = dict(number=f"proximal (calcar) resorption: {text_a}",
                              verdict="agrees" if ok_a else "disagrees", cause="", flip="")
    return dict(created=time.strftime("%Y-%m-%d %H:%M"), criteria=dict(similar_rel=SIMILAR_REL, floor=FLOOR),
                runs={n: dict(status=s["status"], iterations=s["iterations"], time=s["time"],
                              reason=s.get("reason", "")) for n, s in summaries.items()},
                comparisons=rows, verdicts=verdicts)


FIGURE_CASES = (("t7c1", "screws 0.48 mm, 100 %"), ("t7c3", "screws 0.24 mm, 38 %"),
                 ("t7c1n", "screws 0.36 / 0.48 mm"), ("t7c6", "beads 0.25 mm, 100 %"))
"""The cases of the interface figure: the interface resorption (ingrowth lost) over time."""


def figures(runs: Path, outdir: Path, options=()) -> dict:
    """``loop_interface.png`` (interface resorption, the ingrowth lost, against remodeling time for
    :data:`FIGURE_CASES`, shipped and with each option that has a run) and
    ``loop_trochanter.png`` (the normal move of Table 8 case 1's trochanter block surface at
    the stop, shipped and with each trochanter option). Returns {name: file} of those written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = {}
    fig, axes = plt.subplots(1, len(FIGURE_CASES), figsize=(3.2 * len(FIGURE_CASES), 3.2), sharey=True)
    for ax, (name, label) in zip(axes, FIGURE_CASES):
        for k, option in enumerate(("",) + tuple(options)):
            d = run_dir(runs / _slug(option) if option else runs, name)
            if not (d / "summary_with_wall.json").exists():
                continue
            run = _loaded(d)
            length = (run.series["interface_resorption_area_medial_mm2"]
                      + run.series["interface_resorption_area_lateral_mm2"])
            ax.plot(run.t, length, "-" if not option else "--", color=f"C{k}", lw=1.2,
                    label=option or "shipped")
        ax.set_title(f"{name}: {label}", fontsize=8)
        ax.set_xlabel("remodeling time")
    axes[0].set_ylabel("interface resorption (ingrowth lost),\nmedial + lateral (mm²)")
    axes[0].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(outdir / "loop_interface.png", dpi=110)
    plt.close(fig)
    written["loop_interface"] = "loop_interface.png"
    import numpy as np

    fig, ax = plt.subplots(figsize=(6.5, 3.4))
    for k, option in enumerate(("",) + tuple(TROCHANTER_OPTIONS)):
        d = run_dir(runs / _slug(option) if option else runs, "t8c1")
        if not (d / "summary_with_wall.json").exists():
            continue
        run = _loaded(d)
        normals = run.geometry0.surfaces["periosteal_lateral"].normals
        start = run.pos0["periosteal_lateral"]
        end = run.surfaces_at(float(run.t[-1]))["periosteal_lateral"]
        block = start[:, 0] > start[:, 0].min() + 1e-6
        p0 = start[block]
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p0, axis=0), axis=1))])
        move = np.einsum("ij,ij->i", end[block] - p0, normals[block])
        if not option:
            ax.axvline(arc[int(np.argmax(p0[:, 0] >= p0[:, 0].max() - 1e-6))], color="0.6", lw=0.6, ls=":")
        ax.plot(arc, move, "-", color=f"C{k}", lw=1.2,
                label=f"{option or 'shipped 15 × 40 block'} (t {run.t[-1]:.0f})")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("arc length along the block: lower edge, lower lateral corner (dotted), lateral side (mm)", fontsize=8)
    ax.set_ylabel("normal move at the stop (mm)\n< 0 resorbed, > 0 deposited")
    ax.set_title("Table 8 case 1: the trochanter block's periosteal surface", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(outdir / "loop_trochanter.png", dpi=110)
    plt.close(fig)
    written["loop_trochanter"] = "loop_trochanter.png"
    return written


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(ROOT / "runs" / "cases"), help="run directories (default runs/cases)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes for missing runs (default 2)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "reproduction" / "loop.json"))
    ap.add_argument("--no-sensitivity", dest="sensitivity", action="store_false",
                    help="do not re-run the disagreeing comparisons with the options")
    ap.add_argument("--options", nargs="+", choices=sorted(OPTIONS), default=list(OPTIONS),
                    help="options the disagreeing comparisons are re-run with (default: all)")
    a = ap.parse_args(argv)
    runs = Path(a.runs)
    ensure_runs(runs, sorted(set(MODEL_A) | set(MODEL_B) | set(AXISYM) | set(EXTRA_CASES), key=_key), a.jobs)
    data = study(runs, a.jobs, a.options if a.sensitivity else ())
    data["figures"] = figures(runs, Path(a.out).parent, a.options if a.sensitivity else ())
    Path(a.out).write_text(json.dumps(data, indent=1))
    for ref, v in data["verdicts"].items():
        print(f"{ref}: {v['verdict']} — {v['number']}")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
