"""docs/plugins.md stays true: its code is the example package's code, its case validates
through the plugin (loaded from the example's source, without installing it) and the error
it quotes is the one hipstab gives."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from hipstab.config.case import load_case, loads
from hipstab.support.errors import InputError
from hipstab.registry import BUILTIN_PLUGINS, Registry, create_plugin_manager
from hipstab.config.resolve import resolve

ROOT = Path(__file__).resolve().parents[3]
DOC = (ROOT / "docs" / "plugins.md").read_text(encoding="utf-8")
PKG = ROOT / "examples" / "plugins" / "hipstab-trapezoid"
CASE = PKG / "cases" / "mixed_trapezoid.toml"


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.+?)\n```", DOC, re.S)


def _package_text():
    return "\n".join(p.read_text(encoding="utf-8") for p in sorted(PKG.rglob("*"))
                     if p.suffix in (".py", ".toml"))


def test_doc_code_is_the_package_code():
    text = _package_text()
    lines = [ln.rstrip() for block in _blocks("python") + _blocks("toml") for ln in block.splitlines()
             if ln.strip() and ln.strip() != "..."]
    missing = [ln for ln in lines if ln not in text]
    assert len(lines) > 40 and not missing, missing


@pytest.fixture
def registry(monkeypatch):
    monkeypatch.syspath_prepend(str(PKG / "src"))
    monkeypatch.delitem(sys.modules, "hipstab_trapezoid", raising=False)
    pm = create_plugin_manager(builtins=BUILTIN_PLUGINS + ("hipstab_trapezoid",), entry_points=False)
    return Registry.from_plugin_manager(pm)


def test_the_case_validates_through_the_plugin(registry):
    r = resolve(load_case(CASE), str(CASE), registry=registry)
    model = r.segments[0].model
    assert model.name == "trapezoid" and (model.tooth_height_mm, model.crest_width_mm) == (0.3, 0.15)


def test_the_quoted_error(registry):
    text = CASE.read_text(encoding="utf-8").replace("tooth_height_mm = 0.3", "tooth_height_mm = 0.05")
    with pytest.raises(InputError) as err:
        resolve(loads(text, "mixed_trapezoid.toml"), "mixed_trapezoid.toml", registry=registry)
    quoted = " ".join(re.search(r"`(mixed_trapezoid\.toml: .+?)`", DOC, re.S).group(1).split())
    assert str(err.value) == quoted
