"""examples/clinical.py: docs/clinical.md is rendered from the study's numbers alone."""

import json
import sys
from pathlib import Path

EX = Path(__file__).resolve().parents[3] / "examples"
sys.path.insert(0, str(EX))

import clinical as cl  # noqa: E402

DOC = EX.parent / "docs" / "clinical.md"
DATA = EX.parent / "docs" / "clinical" / "clinical.json"


def test_the_shipped_page_is_what_its_numbers_render():
    """docs/clinical.md was written by render() from docs/clinical/clinical.json (regenerate
    both with python examples/clinical.py)."""
    data = json.loads(DATA.read_text())
    figures = {k: f"clinical/gruen_{k}.png" for k in data["cases"]}
    if "ensemble" in data:  # the study's ensemble: its bands figure
        figures["bands"] = "clinical/bands.png"
    assert DOC.read_text() == cl.render(data, figures)
    assert all((DOC.parent / f).exists() for f in figures.values())


def test_findings_follow_the_numbers():
    data = json.loads(DATA.read_text())
    for r in data["comparisons"]:  # make every comparison agree: the text must say so
        r["within_dexa_precision"] = r["residual_pct"] is not None
    text = "\n".join(cl.findings(data))
    n = sum(1 for r in data["comparisons"] if r["case"] == "t8c1" and r["residual_pct"] is not None)
    assert f"{n} of {n} cohort values agree" in text
