"""docs/plugins.md stays true: its code is the example package's code, its Python blocks
written into files are a working plugin (registered, passing the kit, its tests run), its case
validates through the plugin (loaded from the example's source, without installing it) and the
error it quotes is the one hipstab gives."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

from hipstab.config.case import load_case, loads
from hipstab.support.errors import InputError
from hipstab.registry import BUILTIN_PLUGINS, Registry, create_plugin_manager
from hipstab.config.resolve import resolve
from hipstab.testing import check_local_model

ROOT = Path(__file__).resolve().parents[3]
DOC = (ROOT / "docs" / "plugins.md").read_text(encoding="utf-8")
PKG = ROOT / "examples" / "plugins" / "hipstab-trapezoid"
CASE = PKG / "cases" / "mixed_trapezoid.toml"


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.+?)\n```", DOC, re.S)


MARKER = re.compile(r"# (\S+\.py)\n")
PACKAGE_FILES = {"src/hipstab_trapezoid/__init__.py", "src/hipstab_trapezoid/model.py", "tests/test_trapezoid.py"}


def _files() -> dict[str, str]:
    """The Python blocks of the page by the file their first line names, concatenated in order."""
    files: dict[str, str] = {}
    for block in _blocks("python"):
        m = MARKER.match(block + "\n")
        assert m, f"a Python block of docs/plugins.md names no file: {block[:60]!r}"
        files[m.group(1)] = files.get(m.group(1), "") + block[m.end():] + "\n\n"
    return files


def _package_text():
    return "\n".join(p.read_text(encoding="utf-8") for p in sorted(PKG.rglob("*"))
                     if p.suffix in (".py", ".toml"))


def test_doc_code_is_the_package_code():
    text = _package_text()
    files = _files()
    lines = [ln.rstrip() for name in sorted(PACKAGE_FILES) for ln in files[name].splitlines() if ln.strip()]
    lines += [ln.rstrip() for block in _blocks("toml") for ln in block.splitlines() if ln.strip()]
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


@pytest.fixture
def fresh_trapezoid(monkeypatch):
    """``hipstab_trapezoid`` unimported before and after the test (whichever copy it loads)."""
    def forget():
        for name in [m for m in sys.modules if m == "hipstab_trapezoid" or m.startswith("hipstab_trapezoid.")]:
            del sys.modules[name]
    forget()
    yield monkeypatch
    forget()


def test_the_page_is_a_working_plugin(tmp_path, fresh_trapezoid):
    """Every Python block runs: the page's files, written out as they are, are a package that
    imports only hipstab.plugin, registers, passes the kit and the page's own tests (the
    conformance test's 64 corners excepted: the example package's CI runs that test)."""
    files = _files()
    assert PACKAGE_FILES <= set(files)
    for name, text in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    fresh_trapezoid.syspath_prepend(str(tmp_path / "src"))
    pm = create_plugin_manager(builtins=BUILTIN_PLUGINS + ("hipstab_trapezoid",), entry_points=False)
    Model = Registry.from_plugin_manager(pm).local_model("trapezoid")
    assert Path(sys.modules[Model.__module__].__file__).is_relative_to(tmp_path)
    check_local_model(Model(), n_h=3, corners=False)
    assert round(float(Model().s_max(0.2, 5.0, 0.3)), 2) == 299.54       # the package's doctest
    spec = importlib.util.spec_from_file_location("doc_test_trapezoid", tmp_path / "tests" / "test_trapezoid.py")
    tests = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tests)
    tests.test_s_max_grows_with_pressure_and_ingrowth()
    assert callable(tests.test_conformance)
    others = {name: text for name, text in files.items() if name not in PACKAGE_FILES}
    for name, text in others.items():                 # the other blocks run on their own
        exec(compile(text, f"docs/plugins.md:{name}", "exec"), {"__name__": "doc_block"})
