"""The package's import graph: no cycles, no import from a lower layer into a higher one,
and no module importing another module's private (underscore) name.

Every module of `rotorjax` is read with `ast` (nothing is imported), and every import
counts, those inside functions included. A module belongs to the layer of its top-level
name under `rotorjax` (the folder `_model` and everything under `rotorjax/_model/` is one
layer; the package `rotorjax` itself is `__init__`); a module no layer names fails.
"""

import ast
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "rotorjax"

# Bottom up; a module imports only from its own layer or lower ones. The layers are the
# package's folders: `_model` holds the parameters, vector fields, contact laws, the FE rotor,
# the statics and the shared validation (`_misc`) and labelled-dataset (`_dataset`) helpers
# that every result's `to_xarray` reads; `presets` is the model layer's public module.
LAYERS = (
    ("ground", ("_results", "_layout", "_custom_types")),
    ("model", ("_model", "presets")),
    ("integration", ("_integrate",)),
    ("analysis and batch", ("_analysis", "_batch")),
    ("identification", ("_identify",)),
    ("files and figures", ("_io", "plot")),
    ("entry points", ("_cli", "__init__")),
)

# No exceptions: every import points down or sideways, and no private name crosses modules.
ALLOWED_UPWARD: set = set()
ALLOWED_PRIVATE: set = set()


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package."""
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = path.relative_to(ROOT.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _package(module: str) -> str:
    """The package a module's relative imports start from."""
    return module if MODULES[module].name == "__init__.py" else module.rsplit(".", 1)[0]


def imports_of(module: str, skip=frozenset()) -> list[tuple[str, str | None]]:
    """(imported module, imported name or None) for every import of `module` inside the
    package, at any depth of the file, but the import nodes whose `id` is in `skip`."""
    tree = ast.parse(MODULES[module].read_text(), filename=str(MODULES[module]))
    found = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            found += [(a.name, None) for a in node.names if a.name.split(".")[0] == "rotorjax"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package(module).split(".")
                base = base[: len(base) - (node.level - 1)]
                if node.module:
                    base += node.module.split(".")
                base = ".".join(base)
            elif (node.module or "").split(".")[0] == "rotorjax":
                base = node.module
            else:
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.append((sub, None) if sub in MODULES else (base, alias.name))
    return [(target, name) for target, name in found if target in MODULES]


GRAPH = {m: sorted({t for t, _ in imports_of(m) if t != m}) for m in MODULES}


def _top(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _layer(module: str) -> int | None:
    top = _top(module)
    for index, (_, names) in enumerate(LAYERS):
        if top in names:
            return index
    return None


def test_every_module_has_a_layer():
    missing = sorted(m for m in MODULES if _layer(m) is None)
    assert not missing, f"modules in no layer of tests/test_layers.py: {missing}"


def test_no_import_reaches_up_a_layer():
    upward = []
    for module, targets in GRAPH.items():
        for target in targets:
            low, high = _layer(module), _layer(target)
            if None in (low, high) or high <= low or (module, target) in ALLOWED_UPWARD:
                continue
            upward.append(f"{module} ({LAYERS[low][0]}) imports {target} ({LAYERS[high][0]})")
    assert not upward, "imports into a higher layer:\n" + "\n".join(upward)


def _cycle() -> list[str] | None:
    """One import cycle (the modules in order, the first repeated), or None."""
    edges = {m: [t for t in ts if (m, t) not in ALLOWED_UPWARD] for m, ts in GRAPH.items()}
    state, stack = defaultdict(int), []

    def visit(node):
        state[node], stack[len(stack) :] = 1, [node]
        for nxt in edges[node]:
            if state[nxt] == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if state[nxt] == 0:
                found = visit(nxt)
                if found:
                    return found
        state[node] = 2
        stack.pop()
        return None

    for start in sorted(edges):
        if state[start] == 0:
            stack.clear()
            found = visit(start)
            if found:
                return found
    return None


def test_no_import_cycle():
    cycle = _cycle()
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_no_private_name_crosses_modules():
    crossing = sorted(
        (module, target, name)
        for module in MODULES
        for target, name in imports_of(module)
        if name and name.startswith("_") and not name.startswith("__") and target != module
    )
    unexpected = [c for c in crossing if c not in ALLOWED_PRIVATE]
    assert not unexpected, "private names imported from another module:\n" + "\n".join(
        f"{m} imports {n} from {t}" for m, t, n in unexpected
    )
    stale = sorted(ALLOWED_PRIVATE - set(crossing))
    assert not stale, f"ALLOWED_PRIVATE lists imports that are gone; delete them: {stale}"


@pytest.mark.parametrize("module", ["rotorjax._results", "rotorjax._layout"])
def test_ground_modules_import_nothing_of_the_package(module):
    assert GRAPH[module] == []
