"""Remodeling stimuli of 3-D strain and stress amplitudes: the layout, core's stimuli in 3-D,
and the lookup that refuses a stimulus written for 2-D components only.

The stimulus hook (``hipstab_stimulus_functions``) hands a function 2-D component arrays:
(…, 3) plane strain ``(exx, eyy, exy)`` or (…, 4) axisymmetric ``(err, ezz, erz, ett)``, tensor
(not engineering) shear, stresses in the same order (MPa). The 3-D layout is the six
components of the symmetric tensor in Voigt order with tensor shear, :data:`VOIGT_3D`
``(exx, eyy, ezz, eyz, exz, exy)`` (stress likewise). Core's own stimuli cannot take it (their
code is part of the databases' code fingerprint and refuses 6 components), so their 3-D forms
live here: :func:`volumetric_3d` (λ·|tr Δε|, the same invariant) and
:func:`strain_energy_density_3d` (λ·½ Δσ:Δε). A plane-strain state (ε_zz = ε_xz = ε_yz = 0)
gives the 2-D values exactly, an axisymmetric state written in its cylindrical frame the
axisymmetric ones (tested). A third-party function declares that it takes the 3-D layout by
the attribute ``accepts_3d = True``; any other is refused by :func:`stimulus_3d` with a
message naming it, before a 3-D analysis solves anything.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from hipstab.science import stimuli

VOIGT_3D = ("xx", "yy", "zz", "yz", "xz", "xy")
"""Component order of the 3-D stimulus layout (tensor shear): (…, 6) arrays."""

_IJ = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


def components_3d(tensors: np.ndarray) -> np.ndarray:
    """(…, 3, 3) symmetric tensors → (…, 6) components in :data:`VOIGT_3D` order (tensor shear).

    >>> components_3d(np.array([[1.0, 6, 5], [6, 2, 4], [5, 4, 3]])).tolist()
    [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    """
    t = np.asarray(tensors, float)
    return np.stack([t[..., i, j] for i, j in _IJ], axis=-1)


def volumetric_3d(strain, stress, factor: float = 1.0) -> np.ndarray:
    """S = λ·|tr Δε| of (…, 6) components (``stress`` unused): core's ``volumetric`` in 3-D."""
    e = np.asarray(strain, float)
    return factor * np.abs(e[..., 0] + e[..., 1] + e[..., 2])


def strain_energy_density_3d(strain, stress, factor: float = 1.0) -> np.ndarray:
    """S = λ·½ Δσ:Δε (MPa) of (…, 6) components: core's ``strain_energy_density`` in 3-D
    (each shear counted twice, the tensor's two off-diagonal entries)."""
    e = np.asarray(strain, float)
    s = np.asarray(stress, float)
    w = (s[..., :3] * e[..., :3]).sum(axis=-1) + 2.0 * (s[..., 3:] * e[..., 3:]).sum(axis=-1)
    return factor * 0.5 * w


_CORE_3D = {stimuli.volumetric: volumetric_3d, stimuli.strain_energy_density: strain_energy_density_3d}


def stimulus_3d(function: Callable[..., np.ndarray]) -> Callable[..., np.ndarray]:
    """The form of a registered stimulus ``function`` that takes (…, 6) 3-D components.

    Core's own stimuli map to their 3-D forms here; a function with ``accepts_3d = True`` is
    returned as it is; any other raises ``ValueError`` (a function written for (…, 3) or
    (…, 4) components would misread six, e.g. take exx + eyy for the trace).

    >>> stimulus_3d(stimuli.volumetric) is volumetric_3d
    True
    """
    if function in _CORE_3D:
        return _CORE_3D[function]
    if getattr(function, "accepts_3d", False):
        return function
    name = getattr(function, "__qualname__", repr(function))
    raise ValueError(f"stimulus {name} takes 2-D strain components only ((…, 3) plane or (…, 4) "
                     "axisymmetric); a 3-D global model needs one that takes (…, 6) "
                     "(exx, eyy, ezz, eyz, exz, exy, tensor shear) and says so by "
                     "`accepts_3d = True`")


def surface_stimulus(strain: np.ndarray, stress: np.ndarray, surfaces: Mapping,
                     function: Callable[..., np.ndarray], factor: float) -> dict[str, np.ndarray]:
    """S (k,) at each surface's points from nodal amplitudes Δε (P, 3, 3) and Δσ (P, 3, 3; MPa).

    ``surfaces`` maps names to objects with ``points`` (:class:`~.surface3d.Surface3D`);
    ``function`` is a 3-D stimulus (:func:`stimulus_3d`)."""
    out = {}
    for name, s in surfaces.items():
        idx = np.asarray(s.points, np.int64)
        out[name] = np.asarray(function(components_3d(strain[idx]), components_3d(stress[idx]), factor),
                               float).reshape(len(idx))
    return out
