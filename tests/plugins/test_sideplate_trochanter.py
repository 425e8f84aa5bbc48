"""global_sideplate trochanter options (issue 12): taper, abductor spread, medial component."""

import numpy as np
import pytest

from hipstab.config.materials import BUILTIN_MATERIALS as M
from hipstab.plugins.global_sideplate.model import SideplateModel


def _block_area(g, R=20.0):
    """Area (mm²) of the bone elements lying beyond x = R (the trochanter block)."""
    m = g.mesh
    area = 0.0
    for e in np.flatnonzero(m.region == m.region_names.index("bone")):
        c = m.geom[e, :4]
        if c[:, 0].min() >= R - 1e-9:
            x, y = c[:, 0], c[:, 1]
            area += 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    return area


def test_taper_shrinks_the_block_as_a_trapezoid():
    full = _block_area(SideplateModel(variant="B").build("coarse", M["titanium"]))
    half = _block_area(SideplateModel(variant="B", trochanter_taper=0.5).build("coarse", M["titanium"]))
    assert full == pytest.approx(15.0 * 40.0)
    assert half == pytest.approx(15.0 * 40.0 * (1 - 0.5 / 2))    # trapezoid 15 → 7.5 mm


def test_taper_outside_range_is_refused():
    with pytest.raises(ValueError, match="trochanter_taper"):
        SideplateModel(variant="B", trochanter_taper=1.0)


@pytest.mark.parametrize("spread", ["point", "top"])
def test_abductor_totals_and_medial_component(spread):
    m = SideplateModel(variant="B", abductor_spread=spread, abductor_medial_ratio=0.653)
    g = m.build("coarse", M["titanium"])
    f = m.loads(g, abductor_axial_N=2100.0)
    top = g.load_sets["trochanter_top"]
    assert np.isclose(f[:, 1].sum(), 2100.0) and np.isclose(f[:, 0].sum(), -0.653 * 2100.0)
    loaded = np.flatnonzero(np.abs(f[top, 1]) > 0)
    assert len(loaded) == (1 if spread == "point" else len(top))
    if spread == "top":   # uniform traction: 1:4:1 per quadratic edge, ends carry 1/12 each
        assert np.isclose(f[top[0], 1], 2100.0 / 12)
