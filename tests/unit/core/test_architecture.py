"""Architecture invariant: core imports no plugin module (AST scan of every core file)."""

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
             if m == "plugins" or m.startswith("plugins.")]
    assert not leaks, leaks


def test_plugins_do_not_import_each_other():
    root = CORE.parent / "plugins"
    for pkg in sorted(p for p in root.iterdir() if p.is_dir() and (p / "__init__.py").exists()):
        for path in pkg.rglob("*.py"):
            for m in _imports(path):
                if m.startswith("plugins."):
                    assert m.split(".")[1] == pkg.name, f"{path}: imports {m}"
