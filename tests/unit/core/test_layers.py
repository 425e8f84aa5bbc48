"""The import graph of ``src/hipstab`` (every import, at module level or inside a function):
no cycles, and the layers: the engines know nothing above them, the feedback loop does not
import the runs or the command line, nothing below the command line imports it."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[3] / "src"


def _modules() -> dict[str, Path]:
    out = {}
    for p in (SRC / "hipstab").rglob("*.py"):
        parts = p.relative_to(SRC).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


def _is_type_checking(node) -> bool:
    """An ``if TYPE_CHECKING:`` block."""
    if not isinstance(node, ast.If):
        return False
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """module → the package modules it imports at run time (relative imports resolved;
    ``from a import b`` names the submodule a.b where there is one; imports under
    ``if TYPE_CHECKING:`` left out)."""
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        tree = ast.parse(path.read_text(encoding="utf-8"))
        typing_only = {id(n) for block in ast.walk(tree) if _is_type_checking(block)
                       for n in ast.walk(block)}  # annotations only: no import at run time
        for node in ast.walk(tree):
            if id(node) in typing_only:
                continue
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in modules:
                    t = t.rpartition(".")[0]
                if t and t != name:
                    graph.setdefault(name, set()).add(t)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def layer_breaks(graph, below: str, above: tuple[str, ...]) -> list[str]:
    """Imports from the modules under ``below`` of a module under one of ``above``."""
    return [f"{a} -> {b}" for a, bs in graph.items() if a == below or a.startswith(below + ".")
            for b in bs if any(b == x or b.startswith(x + ".") for x in above)]


GRAPH = import_graph(_modules())
ALL = tuple(sorted({m.split(".")[1] for m in GRAPH if "." in m} | {"api", "version"}))


def test_no_import_cycles():
    assert len(GRAPH) > 100
    assert not cycles(GRAPH), cycles(GRAPH)


def test_cycles_are_found():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert not cycles({"a": {"b"}, "b": {"c"}})


def test_engines_know_nothing_above_them():
    above = tuple(f"hipstab.{p}" for p in ALL if p not in ("engines", "support"))
    assert not layer_breaks(GRAPH, "hipstab.engines", above)
    assert not [a for a, bs in GRAPH.items() if a.startswith("hipstab.engines") and "hipstab" in bs]


def test_the_loop_does_not_import_runs_or_the_command_line():
    assert not layer_breaks(GRAPH, "hipstab.feedback", ("hipstab.runs", "hipstab.cli", "hipstab.api"))
    for low in ("hipstab.database", "hipstab.globalmodel", "hipstab.local", "hipstab.config",
                "hipstab.science", "hipstab.support"):
        assert not layer_breaks(GRAPH, low, ("hipstab.feedback", "hipstab.runs", "hipstab.cli", "hipstab.api")), low


def test_layer_breaks_are_found():
    g = {"hipstab.engines.fem.x": {"hipstab.config.case"}, "hipstab.feedback.run": {"hipstab.runs.sweep"}}
    assert layer_breaks(g, "hipstab.engines", ("hipstab.config",)) == ["hipstab.engines.fem.x -> hipstab.config.case"]
    assert layer_breaks(g, "hipstab.feedback", ("hipstab.runs",))
