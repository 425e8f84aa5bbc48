"""Diagnostics behind docs/convergence.md, one subcommand per candidate.

    python examples/convergence_checks.py ends cases/table7/case1.toml [...]   # end stresses vs mesh
    python examples/convergence_checks.py tolerance cases/table7/case6.toml     # contact tol_gap
    python examples/convergence_checks.py calcar cases/table7/case6.toml        # wall columns
    python examples/convergence_checks.py clamped RUN_DIR [...]                 # where lookups clamp
    python examples/convergence_checks.py detach RUN_DIR [...]                  # detachment times
    python examples/convergence_checks.py recheck RUN_DIR                       # a failure, re-solved
    python examples/convergence_checks.py capacity RUN_DIR [...]                # λ* first and last

``recheck`` rebuilds the configuration of a run's last (failed) iteration from its history
and solves it with the current solver and with the reference Uzawa solver
(``src/hipstab/engines/contact/uzawa.py``), checking the Uzawa state's equilibrium and contact laws.
"""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path

import numpy as np


def _initial(path, mesh, counts=None):
    from hipstab.config.case import load_case
    from hipstab.feedback.sites import build_sites
    from hipstab.config.resolve import resolve

    case = load_case(path)
    r = resolve(case, path)
    g = r.global_model.build(mesh, r.implant, counts)
    sites = build_sites(r, g.interface.side, g.interface.s)
    return case, r, g, sites.initial_f_eff(case.interface.initial_f_eff), sites.interference, \
        r.global_model.loads(g, **r.loads)


def ends(paths):
    from hipstab.globalmodel.analysis import two_state_analysis

    for path in paths:
        for mesh in ("coarse", "default", "fine"):
            _, _, g, mu, delta, loads = _initial(path, mesh)
            res = two_state_analysis(g, mu, delta, loads)
            itf = g.interface
            xy = g.mesh.nodes[itf.pairs.bone]
            print(f"## {path} {mesh}: {len(itf)} sites")
            for side in np.unique(itf.side):
                sel = np.flatnonzero(itf.side == side)
                o = sel[np.argsort(itf.s[sel])]
                d = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(xy[o], axis=0), axis=1))])
                for name, arr in (("sx", res.sigma_x), ("sy", res.sigma_y)):
                    a = arr[o]
                    prox = [np.interp(q, d, a) for q in (0, 2.5, 5, 10, 20)]
                    dist = [np.interp(d[-1] - q, d, a) for q in (0, 2.5, 5, 10, 20)]
                    print(f"  {side:7s} {name} proximal @0,2.5,5,10,20 mm " + " ".join(f"{v:7.2f}" for v in prox)
                          + " | distal " + " ".join(f"{v:7.2f}" for v in dist))


def tolerance(paths):
    import hipstab.globalmodel.analysis as A
    from hipstab.engines.contact.solver import solve_contact

    for path in paths:
        _, _, g, mu, delta, loads = _initial(path, "coarse")
        out = {}
        for tol in (1e-5, 1e-7, 1e-9):
            A.solve_contact = functools.partial(solve_contact, tol_gap=tol)
            out[tol] = A.two_state_analysis(g, mu, delta, loads)
        A.solve_contact = solve_contact
        ref = out[1e-9]
        for tol in (1e-5, 1e-7):
            r = out[tol]
            print(path, f"tol_gap {tol:g} vs 1e-9: max|Δσx| {np.abs(r.sigma_x - ref.sigma_x).max():.1e} "
                  f"max|Δσy| {np.abs(r.sigma_y - ref.sigma_y).max():.1e} MPa, "
                  f"max|ΔM| {np.abs(r.micromotion - ref.micromotion).max():.1e} mm")


def calcar(paths):
    from hipstab.globalmodel.analysis import two_state_analysis
    from hipstab.science.remodeling import rate
    from hipstab.config.resolve import remodeling_law

    for path in paths:
        for counts in ({"wall": 1, "iface": 10, "below": 6}, {"wall": 1}, {"wall": 2}, {"wall": 4},
                       {"wall": 4, "iface": 64}):
            case, _, g, mu, delta, loads = _initial(path, "default", counts)
            res = two_state_analysis(g, mu, delta, loads)
            law = remodeling_law(case)
            for name in ("calcar", "lateral_corner"):
                xy = g.mesh.nodes[g.surfaces[name].nodes]
                seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
                ds = np.zeros(len(xy))
                ds[:-1] += seg / 2
                ds[1:] += seg / 2
                u = rate(res.stimulus[name], law)
                print(path, counts, name, f"resorption rate {np.sum(np.minimum(u, 0) * ds):.5f} mm²/time")


def _history(d):
    import zarr

    g = zarr.open_group(f"{d}/history.zarr", mode="r")
    return g, int(np.asarray(g["committed"][:]).sum())


def clamped(dirs):
    for d in dirs:
        g, n = _history(d)
        sx, sy = np.asarray(g["sites/sigma_x"][:n]), np.asarray(g["sites/sigma_y"][:n])
        det = np.asarray(g["sites/detached"][:n]).astype(bool)
        a = dict(g.attrs)
        side, s = np.asarray(a["site_side"]), np.asarray(a["site_s"])
        y = np.asarray(g["sites/y"][0])
        length = {k: np.ptp(y[side == k]) for k in np.unique(side)}
        dist = np.array([min(s[i], 1 - s[i]) * length[side[i]] for i in range(len(s))])
        over = ((np.abs(sx) > 30) | (np.abs(sy) > 30)) & ~det
        dd = np.broadcast_to(dist, over.shape)[over]
        print(d, f"nodal σ beyond ±30 MPa: {over.sum()} site-iterations, within 5 mm of an end "
              f"{(dd < 5).sum()}, beyond {(dd >= 5).sum()}; lookups clamped (after the end zone) "
              f"{int(np.nansum(g['scalars/clamped'][:n]))}")


def detach(dirs):
    for d in dirs:
        g, n = _history(d)
        det = np.asarray(g["sites/detached"][:n]).astype(bool)
        t = np.asarray(g["scalars/time"][:n])
        frac = det.mean(axis=1)
        first = t[np.argmax(det.any(axis=1))] if det.any() else None
        half = t[np.argmax(frac >= 0.5)] if (frac >= 0.5).any() else None
        print(d, f"first detachment t {first}, half detached t {half}, detached at the end {frac[-1]:.2f}")


def recheck(dirs):
    from hipstab.engines.contact.uzawa import solve_contact_uzawa
    from hipstab.engines.fem.assembly import stiffness
    from hipstab.engines.fem.solve import free_dofs
    from hipstab.feedback.run import _replay, load_run_case, setup
    from hipstab.globalmodel.analysis import two_state_analysis
    from hipstab.config.resolve import resolve

    for d in dirs:
        case, hist = load_run_case(Path(d))
        ctx, g0 = setup(resolve(case), "database", quiet=True, build=False)
        n = hist.n_committed
        geo = _replay(ctx, g0, hist, n - 1)
        i = n - 1
        det = hist.site("detached")[i].astype(bool)
        mu = np.where(det, 0.0, hist.site("f_eff")[i])
        delta = np.where(det, -hist.site("gap")[i], ctx.sites.interference)  # the loop's rule
        res = two_state_analysis(geo, mu, delta, ctx.loads)
        print(d, f"iteration {n}: current solver equilibrium={res.equilibrium} ({res.reason[:70]})")
        E, nu = geo.element_materials()
        K = stiffness(geo.mesh, E, nu, geo.axisymmetric)
        pairs, N = geo.interface.pairs, K.shape[0]
        rest = solve_contact_uzawa(K, np.zeros(N), geo.fixed_dofs, pairs, -delta, mu)
        peak = solve_contact_uzawa(K, ctx.loads.ravel(), geo.fixed_dofs, pairs, -delta, mu, u_ref=rest.u,
                                   lam0=rest.force_n, z0=-rest.force_t)
        G, T = pairs.operators(N)
        slip = T @ (peak.u - rest.u)
        fr = free_dofs(N, geo.fixed_dofs)
        resid = K @ peak.u - ctx.loads.ravel() - (G.T @ peak.force_n + T.T @ peak.force_t)
        gap = -delta + G @ peak.u
        wrong = (np.abs(slip) > 1e-6) & (slip * peak.force_t > 0)
        print(f"  Uzawa: rest {rest.converged}, peak {peak.converged}; max slip {np.abs(slip).max():.4f} mm; "
              f"|residual| {np.abs(resid[fr]).max():.2e} N of {np.abs(ctx.loads).max():.0f} N; min gap "
              f"{gap.min():.1e} mm; max(|f_t| − μ f_n) {(np.abs(peak.force_t) - mu * peak.force_n).max():.1e} N; "
              f"friction along the slip at {int(wrong.sum())} pairs; {int((~det).sum())} of {len(det)} attached")


def capacity(dirs):
    """λ* of the first and of the last analysed configuration of each run."""
    from hipstab.feedback.run import _replay, load_run_case, setup
    from hipstab.globalmodel.capacity import load_capacity_factor
    from hipstab.config.resolve import resolve

    for d in dirs:
        case, hist = load_run_case(Path(d))
        ctx, g0 = setup(resolve(case), "database", quiet=True, build=False)
        n = hist.n_committed
        out = []
        for i, geo in ((0, g0), (n - 1, _replay(ctx, g0, hist, n - 1))):
            if i == 0:
                mu, delta = ctx.sites.initial_f_eff(case.interface.initial_f_eff), ctx.sites.interference
            else:  # the state the last iteration analysed (row i-1, or row i of a failed row)
                j = i if hist.statuses()[i] == "failure" else i - 1
                det = hist.site("detached")[j].astype(bool)
                mu = np.where(det, 0.0, hist.site("f_eff")[j])
                delta = np.where(det, -hist.site("gap")[j], ctx.sites.interference)
            out.append(load_capacity_factor(geo, mu, delta, ctx.loads, max_slip=ctx.max_slip)["factor"])
        print(d, f"λ* first {out[0]:.2f}, last (iteration {n}) {out[1]:.2f}")
        (Path(d) / "capacity.json").write_text(json.dumps({"initial": out[0], "last": out[1]}))


if __name__ == "__main__":
    {"ends": ends, "tolerance": tolerance, "calcar": calcar, "clamped": clamped, "detach": detach,
     "recheck": recheck, "capacity": capacity}[sys.argv[1]](sys.argv[2:])
