"""The package's shape: layers import one way, with no cycle; no scene hook is probed."""
import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "isph_teach"
# rank of each top-level part of the package: a module may import only from a lower rank or
# from its own part (README, "Where to change what")
RANKS = {"jit": 0, "sph": 1, "plotting": 1, "pressure": 2, "solvers": 2, "scenes": 3,
         "schemes": 4, "simulation": 5, "studies": 6, "bench": 6, "widgets": 7, "cli": 7,
         "__init__": 7, "__main__": 8}


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        yield ".".join(parts), path, is_pkg


MODULES = {name: (path, is_pkg) for name, path, is_pkg in _modules()}


def _imports(name):
    """Modules of the package that module ``name`` imports (anywhere in it)."""
    path, is_pkg = MODULES[name]
    here = name.split(".") if is_pkg else name.split(".")[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("isph_teach")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("isph_teach"):
                continue
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.add(sub if sub in MODULES else mod)
    return {m for m in out if m in MODULES and m != name}


def _part(module):
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


GRAPH = {name: _imports(name) for name in MODULES}


def test_every_part_of_the_package_has_a_rank():
    assert {_part(m) for m in MODULES} <= set(RANKS)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_upward_import(module):
    mine = _part(module)
    upward = [m for m in GRAPH[module]
              if _part(m) != mine and RANKS[_part(m)] >= RANKS[mine]]
    assert not upward, f"{module} imports {upward} (rank {RANKS[mine]} may only import lower)"


def test_no_import_cycle():
    state = {}

    def visit(m, stack):
        state[m] = "open"
        for n in sorted(GRAPH[m]):
            if state.get(n) == "open":
                raise AssertionError("import cycle: " + " -> ".join(stack + [m, n]))
            if n not in state:
                visit(n, stack + [m])
        state[m] = "done"

    for m in sorted(GRAPH):
        if m not in state:
            visit(m, [])


def test_no_hook_probing_and_no_backend_switch():
    for name, (path, _) in MODULES.items():
        text = path.read_text()
        for bad in ("getattr(scene", "getattr(result.scene", "getattr(self.scene",
                    "def __getattr__", "matplotlib.use(", "METHOD-NOTES", "Done-when"):
            assert bad not in text, f"{name} contains {bad!r}"
