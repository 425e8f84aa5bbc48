"""A 3-D body's pinned factorisation and interface Schur complement by Intel MKL PARDISO.

The same job as :class:`.schur.SubstructuredBody` (the nested dissection in dense numpy
blocks, written when no sparse direct solver with a Schur-complement phase was at hand),
done by PARDISO's supernodal factorisation through ``pypardiso`` (which loads MKL's
``mkl_rt``): one SPD factorisation of the pinned body (``mtype = 2``) for the solves
K_p⁻¹ f, and one with ``iparm[35] = 1``, which returns the dense Schur complement

    S = K_qq − K_qI K_II⁻¹ K_Iq

of the interface DOFs q (the rows flagged in ``perm``) without forming K_II⁻¹ K_Iq. Measured on
the 3-D femur (``bench/global_3d.py``, 2 threads, unloaded, 2026-12-22): at 54 702 unknowns
each body's S (6 207 interface DOFs) in 2.8 s and the whole condensation (S, then the dense
flexibility W) in 20.0 s against 35.7 s by the nested dissection; at 17 436 unknowns 3.1
against 3.9 s; the same S to 4e-15 (relative, max norm), the same W to 3e-12.

:func:`available` says whether the library loads (and ``HIPSTAB_PARDISO=0`` is not set);
:class:`.condensed.Condensation`'s ``method="auto"`` and the 3-D analysis take this path for 3-D
bodies when it does and the nested dissection otherwise, so a machine without MKL (not
x86-64) still runs, more slowly.

Reproducibility: MKL's conditional numerical reproducibility mode is asked for
(``MKL_CBWR=COMPATIBLE`` unless set) before the library loads, so the same input gives the same
bits in every process on one machine, as the kill-and-resume tests require.
"""

from __future__ import annotations

import ctypes
import glob
import os
import sys

import numpy as np
import scipy.sparse as sp

from .schur import SubstructuredBody

_LIB = None


def _library():
    """MKL's ``pardiso`` entry point (loaded once), or None when pypardiso or MKL is missing."""
    global _LIB
    if _LIB is None:
        os.environ.setdefault("MKL_CBWR", "COMPATIBLE")
        if "PYPARDISO_MKL_RT" not in os.environ:   # pypardiso's own search globs all of sys.prefix
            found = sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")), key=len)
            if found:
                os.environ["PYPARDISO_MKL_RT"] = found[0]
        try:
            import pypardiso

            lib = pypardiso.PyPardisoSolver().libmkl
            fn = lib.pardiso
        except (ImportError, OSError, AttributeError):
            _LIB = False
            return None
        i32 = ctypes.POINTER(ctypes.c_int32)
        fn.argtypes = [ctypes.POINTER(ctypes.c_int64), i32, i32, i32, i32, i32, ctypes.c_void_p,
                       i32, i32, i32, i32, i32, i32, ctypes.c_void_p, ctypes.c_void_p, i32]
        fn.restype = None
        _LIB = fn
    return _LIB or None


def available() -> bool:
    """Whether MKL PARDISO can be called here (``HIPSTAB_PARDISO=0`` in the environment says
    no: the numpy path, e.g. to compare the two)."""
    return os.environ.get("HIPSTAB_PARDISO", "1") != "0" and _library() is not None


class _Pardiso:
    """One PARDISO handle on an SPD matrix (upper triangle kept, zero-based CSR)."""

    def __init__(self, A: sp.spmatrix):
        fn = _library()
        if fn is None:
            raise ImportError("MKL PARDISO is not available (pip install pypardiso)")
        self._fn = fn
        U = sp.triu(sp.csr_matrix(A), format="csr")
        U.sort_indices()
        self.n = U.shape[0]
        self._data = np.ascontiguousarray(U.data, float)
        self._ia = U.indptr.astype(np.int32)
        self._ja = U.indices.astype(np.int32)
        self._pt = np.zeros(64, np.int64)
        self._iparm = np.zeros(64, np.int32)
        self._iparm[0] = 1      # iparm set here, not defaults
        self._iparm[1] = 2      # METIS nested-dissection ordering
        self._iparm[9] = 8      # pivot perturbation 1e-8 (unused for SPD without pivoting)
        self._iparm[34] = 1     # zero-based indices
        self._perm = np.zeros(self.n, np.int32)
        self._alive = False

    def _call(self, phase: int, b: np.ndarray, x: np.ndarray, nrhs: int = 1) -> None:
        i32 = ctypes.c_int32
        err = i32(0)
        p32 = ctypes.POINTER(i32)
        self._fn(self._pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), ctypes.byref(i32(1)),
                 ctypes.byref(i32(1)), ctypes.byref(i32(2)), ctypes.byref(i32(phase)),
                 ctypes.byref(i32(self.n)), self._data.ctypes.data, self._ia.ctypes.data_as(p32),
                 self._ja.ctypes.data_as(p32), self._perm.ctypes.data_as(p32), ctypes.byref(i32(nrhs)),
                 self._iparm.ctypes.data_as(p32), ctypes.byref(i32(0)), b.ctypes.data, x.ctypes.data,
                 ctypes.byref(err))
        if err.value != 0:
            raise RuntimeError(f"PARDISO phase {phase} failed with error {err.value}"
                               + (" (the matrix is not positive definite)" if err.value == -4 else ""))

    def factor(self) -> "_Pardiso":
        self._alive = True   # PARDISO holds memory from here on, even when the phase fails
        self._call(12, np.zeros(1), np.zeros(1))
        return self

    def schur(self, rows: np.ndarray) -> np.ndarray:
        """The dense Schur complement onto ``rows`` (sorted ascending; S in that order). The
        handle is released afterwards: it holds a partial factorisation, not one to solve with."""
        rows = np.asarray(rows, np.int64)
        ns = len(rows)
        self._perm[:] = 0
        self._perm[rows] = 1
        self._iparm[35] = 1
        S = np.zeros((ns, ns))
        self._alive = True
        try:
            self._call(12, np.zeros(self.n), S)
        finally:
            self.release()
        return S

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        b = np.asfortranarray(rhs, dtype=float)
        x = np.zeros_like(b)
        self._call(33, b, x, 1 if b.ndim == 1 else b.shape[1])
        return np.ascontiguousarray(x)

    def release(self) -> None:
        """Free PARDISO's memory for this handle (phase −1); idempotent."""
        if self._alive:
            self._alive = False
            self._iparm[35] = 0
            self._call(-1, np.zeros(1), np.zeros(1))

    def __del__(self):
        if getattr(self, "_alive", False) and not sys.is_finalizing():
            self.release()


def schur_complement(A: sp.spmatrix, rows: np.ndarray) -> np.ndarray:
    """S = A_qq − A_qI A_II⁻¹ A_Iq of an SPD sparse ``A`` onto the sorted DOFs ``rows``."""
    h = _Pardiso(A)
    return h.schur(rows)


class PardisoBody(SubstructuredBody):
    """:class:`.schur.SubstructuredBody` with PARDISO's factorisation and Schur complement
    (same members, same flexibility Bi S⁻¹ Biᵀ from the Cholesky factor of S)."""

    @staticmethod
    def _factorise(Kp: sp.csr_matrix) -> _Pardiso:
        try:
            return _Pardiso(Kp).factor()
        except RuntimeError as exc:
            raise ValueError("singular body stiffness: a body is under-supported beyond its rigid "
                             f"modes ({exc})") from exc

    @staticmethod
    def _schur(Kp: sp.csr_matrix, il: np.ndarray, coord: np.ndarray) -> np.ndarray:
        S = schur_complement(Kp, il)
        return 0.5 * (S + S.T)
