"""Architecture invariants: core imports no plugin module, plugins do not import each other, and
nothing imports the folders by their old top-level names (AST scan of every source file)."""

import ast
from pathlib import Path

CORE = Path(__file__).resolve().parents[3] / "core"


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
    root = CORE.parent / "plugins"
    for pkg in sorted(p for p in root.iterdir() if p.is_dir() and (p / "__init__.py").exists()):
        for path in pkg.rglob("*.py"):
            for m in _imports(path):
                if m.startswith("hipstab.plugins."):
                    assert m.split(".")[2] == pkg.name, f"{path}: imports {m}"


def test_no_top_level_core_or_plugins_imports():
    """The installed packages are hipstab.core and hipstab.plugins; `import core` would load a
    second copy of a module from the working directory."""
    root = CORE.parent
    files = [p for d in ("core", "plugins", "tests", "bench", "examples", "hipstab") for p in (root / d).rglob("*.py")]
    bad = [f"{p.relative_to(root)}: {m}" for p in files for m in _imports(p)
           if m.split(".")[0] in ("core", "plugins")]
    assert not bad, bad
