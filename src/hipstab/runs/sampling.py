"""Ensemble inputs: distributions over case values and the samplers that draw them.

A distribution is a TOML table ``{ dist = "...", ... }`` (scipy.stats underneath):

- ``uniform``: ``low``, ``high``;
- ``normal``: ``mean``, ``sd``;
- ``truncnorm``: ``mean``, ``sd``, ``low``, ``high`` (the normal restricted to [low, high]);
- ``lognormal``: ``median``, ``sigma`` (the standard deviation of the value's logarithm);
- ``triangular``: ``low``, ``mode``, ``high``;
- ``choice``: ``values`` (a list of any TOML values), optional ``weights`` (≥ 0, not all 0).

A sampler gives points of the unit hypercube [0, 1)^d, one row per member, and each column
is mapped through its distribution's inverse CDF (``ppf``): ``sobol`` (scrambled Sobol',
scipy.stats.qmc; ``n`` a power of 2), ``lhs`` (Latin hypercube), ``random`` (independent
uniform, numpy's default generator) and ``saltelli`` (SALib's Saltelli design for Sobol
indices without second-order terms: ``n`` base points, a power of 2, give n·(d + 2)
members). The same ``seed`` gives the same points.
"""

from __future__ import annotations

import math
from typing import Any

import attrs
import numpy as np

from hipstab.support.errors import InputError

__all__ = ["Distribution", "parse_distribution", "unit_samples", "n_members", "saltelli_problem", "METHODS",
           "DISTRIBUTIONS"]

DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "normal": ("mean", "sd"),
    "truncnorm": ("mean", "sd", "low", "high"),
    "lognormal": ("median", "sigma"),
    "triangular": ("low", "mode", "high"),
    "choice": ("values",),
}
"""Distribution names → their required parameters (``choice`` also takes ``weights``)."""

METHODS = ("sobol", "lhs", "random", "saltelli")
"""Sampler names of ``[sample] method``."""

U_EDGE = 1e-12
"""Unit samples are clipped to [U_EDGE, 1 − U_EDGE] so unbounded distributions stay finite."""


@attrs.frozen
class Distribution:
    """One input's distribution: its dotted case ``key``, ``kind`` and ``params``."""

    key: str
    kind: str
    params: dict[str, Any] = attrs.field(eq=False)

    def _frozen(self):
        from scipy import stats

        p = self.params
        if self.kind == "uniform":
            return stats.uniform(loc=p["low"], scale=p["high"] - p["low"])
        if self.kind == "normal":
            return stats.norm(loc=p["mean"], scale=p["sd"])
        if self.kind == "truncnorm":
            a, b = ((p["low"] - p["mean"]) / p["sd"], (p["high"] - p["mean"]) / p["sd"])
            return stats.truncnorm(a, b, loc=p["mean"], scale=p["sd"])
        if self.kind == "lognormal":
            return stats.lognorm(s=p["sigma"], scale=p["median"])
        if self.kind == "triangular":
            width = p["high"] - p["low"]
            return stats.triang((p["mode"] - p["low"]) / width, loc=p["low"], scale=width)
        raise AssertionError(self.kind)

    def ppf(self, u: np.ndarray) -> list[Any]:
        """The values at unit-interval probabilities ``u`` (Python floats, or the choices)."""
        u = np.clip(np.asarray(u, float), U_EDGE, 1.0 - U_EDGE)
        if self.kind == "choice":
            w = np.asarray(self.params.get("weights") or [1.0] * len(self.params["values"]), float)
            edges = np.cumsum(w) / w.sum()
            idx = np.minimum(np.searchsorted(edges, u, side="right"), len(w) - 1)
            return [self.params["values"][int(i)] for i in idx]
        return [float(v) for v in self._frozen().ppf(u)]

    def describe(self) -> str:
        """One line: the distribution and its parameters."""
        return f"{self.kind}(" + ", ".join(f"{k}={v!r}" for k, v in self.params.items()) + ")"


def _number(value: Any, file: str, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"must be a finite number, got {value!r}", file=file, field=field)
    return float(value)


def parse_distribution(key: str, spec: Any, file: str) -> Distribution:
    """The :class:`Distribution` of ``[distributions]`` entry ``key = spec``.

    Raises
    ------
    InputError
        Naming ``file`` and ``distributions.<key>[.<parameter>]``: not a table, unknown
        ``dist``, a missing or unknown parameter, a non-number, sd/sigma/median ≤ 0,
        low ≥ high, a mode outside [low, high], a truncation interval missing the bulk, an
        empty choice list or bad weights.
    """
    base = f"distributions.{key}"
    if not isinstance(spec, dict):
        raise InputError("must be a table { dist = ..., ... }", file=file, field=base)
    kind = spec.get("dist")
    if kind not in DISTRIBUTIONS:
        raise InputError(f"unknown distribution {kind!r} (expected one of "
                         f"{', '.join(DISTRIBUTIONS)})", file=file, field=f"{base}.dist")
    need = DISTRIBUTIONS[kind]
    allowed = set(need) | {"dist"} | ({"weights"} if kind == "choice" else set())
    for name in spec:
        if name not in allowed:
            raise InputError(f"unknown parameter of {kind} (expected {', '.join(need)})",
                             file=file, field=f"{base}.{name}")
    for name in need:
        if name not in spec:
            raise InputError(f"required for {kind}", file=file, field=f"{base}.{name}")
    if kind == "choice":
        return _choice(key, spec, file, base)
    p = {name: _number(spec[name], file, f"{base}.{name}") for name in need}

    def bad(name: str, why: str):
        raise InputError(why, file=file, field=f"{base}.{name}")

    for name in ("sd", "sigma", "median"):
        if name in p and p[name] <= 0:
            bad(name, f"must be > 0, got {p[name]:g}")
    if "low" in p and p["low"] >= p["high"]:
        bad("high", f"must be > low = {p['low']:g}, got {p['high']:g}")
    if kind == "triangular" and not p["low"] <= p["mode"] <= p["high"]:
        bad("mode", f"must lie in [low, high] = [{p['low']:g}, {p['high']:g}], got {p['mode']:g}")
    if kind == "truncnorm":
        from scipy import stats

        mass = (stats.norm.cdf((p["high"] - p["mean"]) / p["sd"])
                - stats.norm.cdf((p["low"] - p["mean"]) / p["sd"]))
        if mass < 1e-9:
            bad("low", f"[low, high] holds {mass:.2g} of the normal's probability: choose "
                "bounds near the mean")
    return Distribution(key, kind, p)


def _choice(key: str, spec: dict, file: str, base: str) -> Distribution:
    values = spec["values"]
    if not isinstance(values, list) or not values:
        raise InputError("must be a non-empty list of values", file=file, field=f"{base}.values")
    weights = spec.get("weights")
    if weights is not None:
        if not isinstance(weights, list) or len(weights) != len(values):
            raise InputError(f"must be a list of {len(values)} numbers (one per value)",
                             file=file, field=f"{base}.weights")
        weights = [_number(w, file, f"{base}.weights") for w in weights]
        if min(weights) < 0 or sum(weights) <= 0:
            raise InputError("must be ≥ 0 and not all 0", file=file, field=f"{base}.weights")
    params = {"values": list(values)} | ({"weights": weights} if weights is not None else {})
    return Distribution(key, "choice", params)


def _power_of_two(n: int, method: str, file: str) -> int:
    m = int(round(math.log2(n))) if n > 0 else -1
    if n < 2 or 2 ** m != n:
        raise InputError(f"must be a power of 2 ≥ 2 for method {method!r} (Sobol' points), "
                         f"got {n}", file=file, field="sample.n")
    return m


def n_members(method: str, n: int, d: int) -> int:
    """The number of members a sampler gives for ``n`` and ``d`` inputs."""
    return n * (d + 2) if method == "saltelli" else n


def unit_samples(method: str, n: int, d: int, seed: int, file: str = "<ensemble>") -> np.ndarray:
    """(members, d) points in [0, 1): the design of ``method`` with ``n`` and ``seed``.

    Raises
    ------
    InputError
        An unknown method, n < 1, or n not a power of 2 for sobol/saltelli (``sample.*``).
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r} (expected one of {', '.join(METHODS)})",
                         file=file, field="sample.method")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InputError(f"must be a positive integer, got {n!r}", file=file, field="sample.n")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"must be an integer ≥ 0, got {seed!r}", file=file, field="sample.seed")
    if d < 1:
        raise InputError("required: at least one distribution", file=file, field="distributions")
    if method == "random":
        return np.random.default_rng(seed).random((n, d))
    from scipy.stats import qmc

    if method == "lhs":
        return qmc.LatinHypercube(d, rng=seed).random(n)
    m = _power_of_two(n, method, file)
    if method == "sobol":
        return qmc.Sobol(d, scramble=True, rng=seed).random_base2(m)
    from SALib.sample import sobol as saltelli

    problem = saltelli_problem([f"x{i}" for i in range(d)])
    return saltelli.sample(problem, n, calc_second_order=False, seed=seed)


def saltelli_problem(keys: list[str]) -> dict:
    """SALib's problem dict of a Saltelli design over inputs ``keys`` (unit bounds: each input
    is a monotone map of its unit coordinate, so the indices are the inputs' own)."""
    return {"num_vars": len(keys), "names": list(keys), "bounds": [[0.0, 1.0]] * len(keys)}
