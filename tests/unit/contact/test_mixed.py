"""The mixed-precision Newton step of the 3-D cone solver (:mod:`hipstab.engines.contact.mixed`)
against the double step it replaces (:func:`~hipstab.engines.contact.newton.reduced_step`): the
same dx to round-off on dense systems with open pairs, and the double path's verdict on
singular and all-slipping steps (the same contact states by both paths: ``test_cone.py``);
the in-place mirror of :mod:`~hipstab.engines.contact.schur` against ``np.tril``."""

import numpy as np
import pytest

from hipstab.engines.contact.mixed import STATS_KEYS, mixed_step
from hipstab.engines.contact.newton import reduced_step as _reduced_step


def _system(m, k, seed, cond=1e3):
    """A dense (3m + k) Newton-like system with open pairs' rows as identity rows."""
    rng = np.random.default_rng(seed)
    N = 3 * m + k
    U, _ = np.linalg.qr(rng.standard_normal((N, N)))
    V, _ = np.linalg.qr(rng.standard_normal((N, N)))
    J = U @ np.diag(np.geomspace(1.0, 1.0 / cond, N)) @ V.T * 1e4
    closed = rng.random(m) > 0.2
    for b in range(3):
        rows = b * m + np.flatnonzero(~closed)
        J[rows] = 0.0
        J[rows, rows] = 1.0
    C = rng.standard_normal(N)
    slipping = closed & (rng.random(m) > 0.5)
    return J, C, (None, closed, closed & ~slipping, slipping)


@pytest.mark.parametrize("seed, cond", [(0, 1e2), (1, 1e5), (2, 1e8)])
def test_mixed_step_is_the_double_step_to_round_off(seed, cond):
    m, k = 40, 6
    J, C, aux = _system(m, k, seed, cond)
    stats = {key: 0 for key in STATS_KEYS}
    dx, singular = mixed_step(J, C, aux, m, 3, stats)
    ref, ref_singular = _reduced_step(J, C, aux[1], m, 3)
    assert not singular and not ref_singular
    assert stats["single"] == 1 and stats["double"] == 0
    # both solve J dx = −C to a backward error of ≈ 1e-12 · |J| |dx|: the forward difference
    # is bounded by cond · that
    assert np.abs(dx - ref).max() <= 1e-11 * cond * np.abs(ref).max()
    assert np.abs(J @ dx + C).max() <= 1e-11 * np.abs(J).sum(axis=1).max() * np.abs(dx).max()


def test_singular_and_all_slipping_steps_take_the_double_path():
    m, k = 30, 6
    J, C, aux = _system(m, k, 3)
    closed = aux[1]
    J[3 * m:] = 0.0                                   # the rigid rows vanish: J is singular
    stats = {key: 0 for key in STATS_KEYS}
    dx, singular = mixed_step(J, C, aux, m, 3, stats)
    ref, ref_singular = _reduced_step(J, C, closed, m, 3)
    assert singular and ref_singular and stats["double"] == 1
    assert np.array_equal(dx, ref)
    J, C, aux = _system(m, k, 4)
    all_slip = (None, aux[1], np.zeros(m, bool), aux[1].copy())
    stats = {key: 0 for key in STATS_KEYS}
    dx, _ = mixed_step(J, C, all_slip, m, 3, stats)
    assert stats == {"single": 0, "double": 1, "refinements": 0}
    assert np.array_equal(dx, _reduced_step(J, C, aux[1], m, 3)[0])


@pytest.mark.parametrize("n", [1, 7, 255, 256, 257, 700])
def test_mirror_lower_is_the_tril_sum_bit_for_bit(n):
    from hipstab.engines.contact.schur import _mirror_lower

    S = np.random.default_rng(n).standard_normal((n, n))
    assert np.array_equal(_mirror_lower(S.copy()), np.tril(S) + np.tril(S, -1).T)
