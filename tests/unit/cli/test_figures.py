"""The run figures and ``hipstab report --compare`` on two short axisymmetric runs."""

import numpy as np
import pytest

from hipstab.config.case import loads
from hipstab.cli.main import main
from hipstab.support.errors import InputError
from hipstab.feedback import run
from hipstab.feedback.outputs.compare import compare

CASE = """title = "{title}"
[global]
model = "global_axisym"
mesh = "coarse"
implant_material = "{material}"
[[interface.segments]]
model = "screw"
initial_ingrowth_mm = 0.25
to = 0.5
[[interface.segments]]
model = "smooth"
from = 0.5
[run]
max_iterations = 3
"""


def grow_or_resorb(g, h, sx, sy, m, dt, dt_max=None):
    return np.clip(h + np.where(sy < 0, 2e-4, -2e-4) * dt, 0.02, 0.48), 0


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("runs")
    out = []
    for material in ("steel", "titanium"):
        case = loads(CASE.format(title=f"axisym {material}", material=material))
        run(case, base / material, quiet=True, increment=grow_or_resorb)
        out.append(base / material)
    return out


def _png_ok(path):
    from matplotlib.image import imread

    img = imread(path)
    assert img.shape[0] > 300 and img.shape[1] > 300
    assert img[..., :3].std() > 0.05  # not a blank canvas


def test_run_figures_are_drawn(runs):
    for name in ("outline.png", "smax.png", "ingrowth.png", "history.png"):
        _png_ok(runs[0] / name)


def test_report_compare_draws_two_runs_side_by_side(runs, tmp_path, capsys):
    assert main(["report", str(runs[0]), "--compare", str(runs[1]), "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "compare_outline.png" in out and "status      " in out
    _png_ok(tmp_path / "compare_outline.png")
    _png_ok(tmp_path / "compare_metrics.png")
    with pytest.raises(InputError, match="at least two"):
        compare([runs[0]])
    assert main(["report", str(runs[0]), "--compare", str(tmp_path / "nope")]) == 2


def test_legends_list_only_what_the_figure_has(runs):
    import types

    from hipstab.feedback.history import History
    from hipstab.feedback.outputs import plots as P

    def labels(handles):
        return [h.get_label() for h in handles]

    only_resorbed = {"surfaces": {"a": {"d": np.array([-0.1, -0.2, 0.0])},
                                  "b": {"d": np.zeros(4)}}}
    assert labels(P.outline_legend(only_resorbed, 1.0)) == ["bone, initial", "bone, last",
                                                            "resorbed", "stem"]
    both = {"surfaces": {"a": {"d": np.array([-0.1, 0.0, 0.3, 0.3])}}}
    assert "deposited" in labels(P.outline_legend(both, 9.0))
    assert labels(P.outline_legend({"surfaces": {}}, 1.0)) == ["bone, initial", "bone, last", "stem"]
    # the shipped run has a smooth segment; a case without one gets no "polished segment"
    history = History.open(runs[0] / "history.zarr")
    assert "polished segment" in labels(P.smax_legend(history))
    coated = types.SimpleNamespace(n_committed=3, attrs={"site_group": [0, 0, 1]})
    assert "polished segment" not in labels(P.smax_legend(coated))


def test_a_closeup_where_nothing_moved_says_so():
    """outline.png's close-ups: one whose largest move is below 1 % of the run's (or zero) is
    labelled instead of looking empty; one where bone moved is not."""
    from hipstab.feedback.outputs import plots as P

    assert P.still_note(0.00011, 0.529) == "nothing moved here\n(largest move 0.00011 mm)"
    assert P.still_note(0.0, 0.0) == "nothing moved here\n(largest move 0 mm)"
    assert P.still_note(0.43, 0.529) is None
    assert P.still_note(0.01 * 0.529 * 1.01, 0.529) is None
