"""The stimulus at a remodeling surface by the sampling rule of docs/spec.md §2.

Each front node takes the stimulus at a point a depth ``d_s`` inside the bone along its
inward normal. An end node (a corner: the front meets the implant wall, the symmetry line
or the implant surface) takes it at distance ``d_s`` from the corner along the front and
``d_s`` inside, so the corner's stress singularity (≈ r^-0.38 at the 120° free/roller wedge
of the screw) is never evaluated. The stress there comes from the Somigliana identity
(:meth:`hipstab.engines.bem.Solution.stress_at`), accurate close to the boundary.
"""

from __future__ import annotations

import numpy as np

from hipstab.config.materials import Material
from hipstab.science.remodeling import RemodelingLaw
from hipstab.science.stimuli import plane_strain_from_stress, volumetric


def sample_points(nodes: np.ndarray, normals: np.ndarray, depth: float) -> np.ndarray:
    """(n, 2) sampling points for surface ``nodes`` with outward unit ``normals`` (mm)."""
    nodes = np.asarray(nodes, float)
    normals = np.asarray(normals, float)
    pts = nodes - depth * normals
    for end, nxt in ((0, 1), (-1, -2)):
        t = nodes[nxt] - nodes[end]
        length = np.linalg.norm(t)
        reach = min(depth, 0.45 * float(length))
        pts[end] = nodes[end] + reach * (t / length) - depth * normals[end]
    return pts


def stimulus_from_stress(stress: np.ndarray, material: Material, law: RemodelingLaw,
                         stimulus=volumetric) -> np.ndarray:
    """S from the peak stress (plane strain; the rest state is unloaded) by ``stimulus``
    (a registered stimulus function; default S = λ·|tr Δε|)."""
    strain = plane_strain_from_stress(stress, material.E_MPa, material.nu)
    return stimulus(strain, stress, law.stimulus_factor)


def surface_stimulus(solution, nodes, normals, depth: float, material: Material,
                     law: RemodelingLaw, stimulus=volumetric) -> np.ndarray:
    """Stimulus at every node of one remodeling surface of a solved cell."""
    return stimulus_from_stress(solution.stress_at(sample_points(nodes, normals, depth)),
                                material, law, stimulus)
