"""The plug's 120 random high-friction peak states (the reproduction ../scan_cone.py) through
solve_cone with its augmented-Lagrangian fallback: how many states the Newton leaves to the
fallback, what it makes of them (solved / capacity / slip verdict / unsolved), its time per
state; every solved state checked by test_cone.check_cone_law and the rod's equilibrium.
Run from the repository root: OMP_NUM_THREADS=1 python bench/scan_cone_fallback.py"""
import sys, time, collections, numpy as np
sys.path.insert(0, "tests/unit/contact")
from test_cone import build_plug, _top_load, check_cone_law
from hipstab.engines.contact.cone import solve_cone
from hipstab.engines.contact import cone_al
if len(sys.argv) > 1:
    cone_al.FALLBACK_RHO_FACTORS = tuple(float(a) for a in sys.argv[1].split(","))
if len(sys.argv) > 2:
    cone_al.FALLBACK_RESTART = sys.argv[2] == "restart"
print("restart", cone_al.FALLBACK_RESTART)
print("fallback rho factors", cone_al.FALLBACK_RHO_FACTORS, "max outer", cone_al.FALLBACK_MAX_OUTER)
_fallback, newton_reason = cone_al.fallback, {}


def _recording(*args):
    newton_reason["last"] = args[-1].reason
    return _fallback(*args)


cone_al.fallback = _recording
plug = build_plug(); system, pairs = plug["system"], plug["pairs"]
n = plug["solid"].n_dofs
rng = np.random.default_rng(0)
tally, fb_times = collections.Counter(), []
t_all = time.perf_counter()
for trial in range(120):
    mu = float(rng.choice([5.0, 8.0, 15.0, 30.0, 50.0]))
    mu_arr = mu * rng.uniform(0.2, 1.0, len(pairs.area))
    delta = float(rng.uniform(0.001, 0.02))
    rest = solve_cone(system, np.zeros(n), -delta, mu_arr, pairs.area)
    if not rest.converged:
        print("rest fail", trial, rest.reason[:60]); tally["rest fail"] += 1; continue
    cap = (mu_arr * rest.force_n).sum()
    fz, fx, mz = rng.uniform(-1, 1, 3) * np.array([0.9, 0.6, 0.6])
    f = _top_load(plug, fz * cap, fx * cap, mz * cap * plug["R"])
    peak = solve_cone(system, f, -delta, mu_arr, pairs.area, u_ref=rest.u, lam0=rest.force_n,
                      z0=-rest.force_t, alpha0=rest.rigid)
    if not peak.timings.get("fallback"):
        tally["newton " + ("converged" if peak.converged else peak.reason[:40])] += 1
        continue
    fb_times.append(peak.timings["fallback_s"])
    nr = "newton capacity" if "capacity" in newton_reason["last"] else "newton unconverged"
    if peak.converged:
        check_cone_law(peak, mu_arr)
        fb = -(peak.force_n[:, None] * pairs.normal + peak.force_t[:, :1] * pairs.t1 + peak.force_t[:, 1:] * pairs.t2)
        assert np.allclose(fb.sum(axis=0) + f.reshape(-1, 3).sum(axis=0), 0.0, atol=1e-6 * cap)
        kind = "fallback solved (cone law, equilibrium checked)"
    elif "(fallback" not in peak.reason:
        kind = "fallback undecided: the Newton's state kept"
    elif "capacity" in peak.reason:
        kind = "fallback verdict: capacity exceeded"
    else:
        kind = "fallback verdict: slip > max_slip"
    kind = nr + " -> " + kind
    tally[kind] += 1
    print(trial, mu, kind, "|", peak.reason[:70], f"| fallback {peak.timings['fallback_s']:.2f} s,"
          f" {peak.timings['fallback_iterations']} outer / {peak.timings['fallback_newton_steps']} inner,"
          f" last rho factor {peak.timings['fallback_rho_factor']}", flush=True)
print(dict(tally))
if fb_times:
    print(f"fallback time per state: median {np.median(fb_times):.2f} s, max {max(fb_times):.2f} s,"
          f" total {sum(fb_times):.1f} s; whole scan {time.perf_counter() - t_all:.1f} s")
