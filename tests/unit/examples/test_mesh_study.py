"""examples/mesh_study_fig22.py: the dissertation's global mesh study (Figs. 22–23)."""

import sys
from pathlib import Path

EX = Path(__file__).resolve().parents[3] / "examples"
sys.path.insert(0, str(EX))

import mesh_study_fig22 as ms  # noqa: E402


def test_bonded_interface_stresses_agree_between_the_meshes_away_from_the_ends():
    """§5.5: coarse and finer meshes give the same interface stress distributions except at
    the bone top and the stem tip. Measured: away from the ends (≥ 5 mm) within 1.1 (σ_tt),
    2.6 (σ_nn), 1.8 MPa (τ); at the ends up to 6 MPa — the dissertation reports its maximum
    stresses within 4 MPa."""
    coarse, fine = ms.bonded("coarse", {}), ms.bonded("fine", {})
    d = ms.compare(fine, coarse, 60.0, 160.0)
    for key, (inner, everywhere) in d.items():
        assert inner < 3.0, (key, inner)
        assert everywhere >= inner
    # the bending moment: medial side in axial compression, lateral in tension (MPa)
    mid = lambda r, side: r[side]["sigma_tt"][len(r[side]["y"]) // 2]  # noqa: E731
    assert mid(fine, "medial") < -5.0 < 5.0 < mid(fine, "lateral")
