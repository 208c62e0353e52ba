"""No analysis asks which model it holds: outside the model package `rotorjax/_model/`, no
module tests a model's type (`isinstance(x, RotorParams)`, `issubclass`, a `type(x) is`
comparison) or probes a model for a capability (`hasattr(x, "observed_at")`,
`getattr(x, "state_size", 4)`); a branch on type is a method missing from the model
interface (`AbstractModel`).

The model classes are found, not listed: `RotorParams` and every subclass of
`AbstractModel` that the package defines. A probe is a `hasattr` or a defaulted `getattr`
whose name is an attribute of one of them. Every module is read with `ast`.
"""

import ast
import inspect
from pathlib import Path

import rotorjax as rj
from rotorjax._model._interface import AbstractModel

ROOT = Path(rj.__file__).resolve().parent
MODEL_PACKAGE = ROOT / "_model"

# No exceptions.
ALLOWED: set = set()


def _subclasses(cls) -> set:
    out = set()
    for sub in cls.__subclasses__():
        out |= {sub} | _subclasses(sub)
    return out


MODEL_CLASSES = {rj.RotorParams, AbstractModel} | {
    c for c in _subclasses(AbstractModel) if c.__module__.startswith("rotorjax.")
}
CLASS_NAMES = {c.__name__ for c in MODEL_CLASSES}
MODEL_ATTRIBUTES = {
    name for c in MODEL_CLASSES for name, _ in inspect.getmembers(c) if not name.startswith("__")
} | {f for c in MODEL_CLASSES for f in getattr(c, "__dataclass_fields__", {})}


def _names(node) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)} | {
        n.attr for n in ast.walk(node) if isinstance(n, ast.Attribute)
    }


def _string(node) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def _type_tests(path: Path, root: Path = ROOT.parent) -> list[str]:
    found = []
    tree = ast.parse(path.read_text(), filename=str(path))
    where = path.relative_to(root)
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            name, args = node.func.id, node.args
            if name in ("isinstance", "issubclass") and len(args) == 2:
                hit = _names(args[1]) & CLASS_NAMES
                if hit:
                    found.append(f"{where}:{node.lineno}: {name}(..., {', '.join(sorted(hit))})")
            elif name == "hasattr" and len(args) == 2 and _string(args[1]) in MODEL_ATTRIBUTES:
                found.append(f"{where}:{node.lineno}: hasattr(..., {_string(args[1])!r})")
            elif name == "getattr" and len(args) == 3 and _string(args[1]) in MODEL_ATTRIBUTES:
                found.append(f"{where}:{node.lineno}: getattr(..., {_string(args[1])!r}, default)")
        elif isinstance(node, ast.Compare) and any(
            isinstance(op, (ast.Is, ast.IsNot, ast.Eq, ast.NotEq)) for op in node.ops
        ):
            sides = [node.left, *node.comparators]
            calls_type = any(
                isinstance(s, ast.Call) and isinstance(s.func, ast.Name) and s.func.id == "type"
                for s in sides
            )
            hit = set().union(*(_names(s) for s in sides)) & CLASS_NAMES
            if calls_type and hit:
                found.append(f"{where}:{node.lineno}: type(...) compared with {sorted(hit)}")
    return found


def test_the_walk_knows_the_models(tmp_path):
    # The test can fail: both models and their wrapper are found, and a probe is seen.
    assert {"RotorParams", "RotorModel", "FERotor", "AbstractModel"} <= CLASS_NAMES
    assert {"state_size", "observed_at", "zeta", "omega_bar"} <= MODEL_ATTRIBUTES
    sample = tmp_path / "sample.py"
    sample.write_text(
        "def f(p):\n"
        "    if type(p) is FERotor:\n"
        "        return getattr(p, 'state_size', 4)\n"
        "    return isinstance(p, RotorParams) or hasattr(p, 'observed_at')\n"
    )
    assert len(_type_tests(sample, root=tmp_path)) == 4


def test_no_analysis_asks_which_model_it_holds():
    found = [
        hit
        for path in sorted(ROOT.rglob("*.py"))
        if MODEL_PACKAGE not in path.parents
        for hit in _type_tests(path)
        if hit.split(": ", 1)[0] not in ALLOWED
    ]
    assert not found, "type tests of a model outside rotorjax/_model/:\n" + "\n".join(found)
