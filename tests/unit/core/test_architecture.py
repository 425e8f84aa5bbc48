"""Architecture invariants: core (``src/hipstab`` outside ``plugins/``) imports no plugin module,
plugins do not import each other, and every source file imports by the name its folder has
(AST scan of every source file)."""

import ast
import re
import subprocess
import sys
from pathlib import Path

import attrs

ROOT = Path(__file__).resolve().parents[3]
PACKAGE = ROOT / "src" / "hipstab"


class _Core:
    """The framework's files: ``src/hipstab`` without its built-in plugins."""

    parent = ROOT

    @staticmethod
    def rglob(pattern):
        return (p for p in PACKAGE.rglob(pattern) if (PACKAGE / "plugins") not in p.parents)


CORE = _Core()


def _imports(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module


def test_core_imports_no_plugin():
    files = sorted(CORE.rglob("*.py"))
    assert len(files) > 5
    leaks = [f"{p.relative_to(CORE.parent)}: {m}" for p in files for m in _imports(p)
             if m == "hipstab.plugins" or m.startswith("hipstab.plugins.")]
    assert not leaks, leaks


def test_plugins_do_not_import_each_other():
    root = PACKAGE / "plugins"
    for pkg in sorted(p for p in root.iterdir() if p.is_dir() and (p / "__init__.py").exists()):
        for path in pkg.rglob("*.py"):
            for m in _imports(path):
                if m.startswith("hipstab.plugins."):
                    assert m.split(".")[2] == pkg.name, f"{path}: imports {m}"


PLUGIN_PACKAGES = [p for p in sorted((PACKAGE / "plugins").iterdir()) if (p / "__init__.py").exists()] + [
    ROOT / "examples" / "plugins" / "hipstab-trapezoid" / "src" / "hipstab_trapezoid",
    ROOT / "tests" / "plugins" / "hipstab_groove"]
"""Every plugin package of the repository: the built-ins, the example, the test plugin."""


def foreign_imports(source: str, own: str, file: str = "<source>") -> list[str]:
    """Imports of hipstab modules in ``source`` other than ``hipstab.plugin`` (relative imports
    and imports of the plugin's own package ``own`` are its own business)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                 [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module else [])
        found += [f"{file}:{node.lineno}: {m}" for m in names
                  if m.split(".")[0] == "hipstab" and m != "hipstab.plugin" and m != own
                  and not m.startswith(own + ".")]
    return found


def test_plugins_import_only_hipstab_plugin():
    """A plugin's modules import hipstab only through ``hipstab.plugin`` (docs/spec.md §9.1)."""
    assert len(PLUGIN_PACKAGES) >= 8 and all(p.is_dir() for p in PLUGIN_PACKAGES)
    hits = []
    for pkg in PLUGIN_PACKAGES:
        own = ".".join(pkg.relative_to(ROOT / "src").parts) if (ROOT / "src") in pkg.parents else pkg.name
        hits += [h for path in sorted(pkg.rglob("*.py"))
                 for h in foreign_imports(path.read_text(encoding="utf-8"), own, str(path.relative_to(ROOT)))]
    assert not hits, hits


def test_a_foreign_import_is_caught():
    src = ("from hipstab.plugin import param\nfrom .geometry import box\n"
           "def f():\n    from hipstab.engines.fem import solid3d\n    import hipstab.local.model\n")
    assert [h.split(": ")[1] for h in foreign_imports(src, "hipstab.plugins.x")] == [
        "hipstab.engines.fem", "hipstab.local.model"]


def test_hipstab_plugin_is_imported_first_without_the_feedback_loop():
    """A plugin module imports ``hipstab.plugin`` first (a fresh interpreter): no cycle, and none
    of the feedback loop, runs, databases, CLI or registry comes with it."""
    code = ("import sys, hipstab.plugin as p; print(sorted({m.split('.')[1] for m in sys.modules "
            "if m.startswith('hipstab.')}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    loaded = set(ast.literal_eval(out))
    assert {"engines", "local", "globalmodel"} <= loaded
    assert not loaded & {"feedback", "runs", "cli", "database", "registry", "testing"}, loaded


def test_every_import_names_a_module_of_the_tree():
    """Folders are named as they import: every ``hipstab.…`` import of a source, test, bench or
    example file names a module or package of ``src/hipstab`` (or a name one defines), and no
    file imports the old top-level folders ``core`` / ``plugins``."""
    files = [p for d in ("src", "tests", "bench", "examples") for p in (ROOT / d).rglob("*.py")]
    modules = {".".join(p.relative_to(ROOT / "src").with_suffix("").parts[:-1] if p.name == "__init__.py"
                        else p.relative_to(ROOT / "src").with_suffix("").parts) for p in PACKAGE.rglob("*.py")}
    bad = []
    for p in files:
        for m in _imports(p):
            top = m.split(".")[0]
            if top in ("core", "plugins"):
                bad.append(f"{p.relative_to(ROOT)}: {m}")
            elif top == "hipstab" and m not in modules and m.rsplit(".", 1)[0] not in modules:
                bad.append(f"{p.relative_to(ROOT)}: {m}")
    assert len(modules) > 100
    assert not bad, bad


# --- string coupling: core names no plugin and no plugin-specific surface ------------------

ALLOWED = {("src/hipstab/config/case.py", "screw"): "docs/spec.md §9.1: a segment's default model is \"screw\"",
           **{("src/hipstab/testing/strategies.py", name): "the cases() strategy's defaults draw built-in models"
              for name in ("screw", "bead", "global_axisym")}}
"""(file, string) pairs core may contain, each with the reason."""


def _code_strings(source: str):
    """(line, value) of every string constant in ``source`` that is not a docstring."""
    tree = ast.parse(source)
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            yield node.lineno, node.value


def string_coupling(source: str, names: set[str], file: str = "<source>") -> list[str]:
    """Lines of ``source`` whose code (not docstrings) names one of ``names``."""
    return [f"{file}:{line}: {value!r}" for line, value in _code_strings(source)
            if value in names and (file, value) not in ALLOWED]


def _plugin_names() -> set[str]:
    """Names core must not know: built-in models and their surfaces that are not core roles."""
    from hipstab.globalmodel.protocol import SURFACE_ROLES
    from hipstab.config.materials import BUILTIN_MATERIALS
    from hipstab.registry import Registry, create_plugin_manager

    reg = Registry.from_plugin_manager(create_plugin_manager(entry_points=False))
    names = set(reg.local_models) | set(reg.global_models)
    for cls in reg.global_models.values():
        for variant in ({"variant": "B"} if "variant" in {f.name for f in attrs.fields(cls)} else {}, {}):
            g = cls(**variant).build("coarse", BUILTIN_MATERIALS["titanium"])
            names |= set(g.surfaces) - set(SURFACE_ROLES)
    return names


def test_core_names_no_plugin_and_no_plugin_surface():
    names = _plugin_names()
    assert {"screw", "global_sideplate", "bone_top", "periosteal_medial"} <= names
    hits = [h for p in sorted(CORE.rglob("*.py"))
            for h in string_coupling(p.read_text(encoding="utf-8"), names, str(p.relative_to(CORE.parent)))]
    assert not hits, hits


def test_string_coupling_is_caught():
    """The scan finds what it is for (a test that can fail) and ignores docstrings."""
    coupled = ('"""The calcar or bone_top surface."""\n'
               'def f(model, surfaces):\n'
               '    """Uses \'screw\' in prose only."""\n'
               '    if model.name in ("screw", "bead"):\n'
               '        return surfaces["bone_top"]\n')
    found = string_coupling(coupled, {"screw", "bead", "bone_top"})
    assert [h.split(": ", 1)[1] for h in found] == ["'screw'", "'bead'", "'bone_top'"]


def test_optional_members_are_read_through_the_protocol():
    """core reads optional model members only through protocols.local_member (no getattr with
    a member's name elsewhere)."""
    from hipstab.protocols import OPTIONAL_LOCAL_MEMBERS

    bad = []
    for p in sorted(CORE.rglob("*.py")):
        if p.name == "protocols.py" and p.parent == PACKAGE:
            continue
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in
                    ("getattr", "hasattr") and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant)
                    and node.args[1].value in OPTIONAL_LOCAL_MEMBERS):
                bad.append(f"{p.relative_to(CORE.parent)}:{node.lineno}: {node.args[1].value}")
    assert not bad, bad


# --- doctests in core run without importing a plugin ---------------------------------------

DOCTEST_IMPORT = re.compile(r"^\s*(>>>|\.\.\.)\s.*\b(import\s+hipstab\.plugins|from\s+hipstab\.plugins|"
                            r"import\s+plugins|from\s+plugins)\b", re.M)


def doctest_plugin_imports(source: str, file: str = "<source>") -> list[str]:
    """Doctest lines of ``source``'s docstrings that import a plugin module."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False) or ""
            out += [f"{file}: {m.group(0).strip()}" for m in DOCTEST_IMPORT.finditer(doc)]
    return out


def test_core_doctests_import_no_plugin():
    hits = [h for p in sorted(CORE.rglob("*.py"))
            for h in doctest_plugin_imports(p.read_text(encoding="utf-8"), str(p.relative_to(CORE.parent)))]
    assert not hits, hits


def test_doctest_plugin_import_is_caught():
    src = ('def f():\n    """Example.\n\n    >>> from hipstab.plugins.screw.model import ScrewModel'
           '  # doctest: +SKIP\n    >>> 1\n    1\n    """\n')
    assert len(doctest_plugin_imports(src)) == 1
    assert not doctest_plugin_imports('def f():\n    """>>> from hipstab import bem"""\n')
