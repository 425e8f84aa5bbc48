"""The vectorised assembly against the naive entry-by-entry reference (scipy.quad, QAWC)."""

import numpy as np

from hipstab.engines.bem import Arc, Line, Mesh, NormalStress, Roller, Segment
from hipstab.engines.bem.assembly import assemble
from hipstab.engines.bem.benchmarks import E, NU
from hipstab.engines.bem.reference import assemble_reference


def test_fast_assembly_matches_reference_on_half_disk():
    # a line and an arc: straight and curved singular elements, off-node collocation at
    # both corners (CPV), node collocation at element junctions (rigid-body identity)
    mesh = Mesh([
        Segment(Line((-1.0, 0.0), (1.0, 0.0)), 1, Roller()),
        Segment(Arc((0.0, 0.0), 1.0, 0.0, np.pi), 2, NormalStress(-1.0)),
    ])
    H, G = assemble(mesh, E, NU)
    Hr, Gr = assemble_reference(mesh, E, NU, epsabs=1e-10, epsrel=1e-9)
    assert np.abs(H - Hr).max() < 1e-8 * np.abs(H).max()
    assert np.abs(G - Gr).max() < 1e-8 * np.abs(G).max()
