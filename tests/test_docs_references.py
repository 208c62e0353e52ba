"""Every name a docstring, comment or docs page cites resolves, so that a rename cannot
leave a stale citation behind.

Checked: backticked dotted names `rotorjax.a.b` (imported module by module, then
`getattr`), backticked `_module.name` (a private module of the package, by its last
component, and a name in it), a backticked `_name` alone (a module, or a name some module
or class of the package defines), and paths `rotorjax/...py`, `tests/...py`,
`benchmarks/...py`, `experiments/...py` (the file exists). Nothing is executed but imports
of rotorjax's own modules.
"""

import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import rotorjax

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = Path(rotorjax.__file__).resolve().parent
SOURCES = sorted(
    [*(ROOT / "rotorjax").rglob("*.py"), *(ROOT / "docs").rglob("*.md"), ROOT / "README.md"]
)

# `rotorjax.x.y`, maybe called: `rotorjax.x.y(...)`.
DOTTED = re.compile(r"`(rotorjax(?:\.\w+)+)(?:\(|`)")
# `_module.name` (a private module and one attribute path in it).
PRIVATE = re.compile(r"`(_[a-z]\w*(?:\.\w+)+)(?:\(|`)")
# `_name` or `_name()` alone: a private module, or a name some module or class defines.
BARE = re.compile(r"`(_[a-z]\w*)(?:\(\))?`")
PATH = re.compile(r"\b((?:rotorjax|tests|benchmarks|experiments)/[\w/]*\w\.py)\b")


def _modules() -> dict[str, list[str]]:
    """Last component -> the full names of the package's modules that end in it."""
    found = {}
    for info in pkgutil.walk_packages(rotorjax.__path__, "rotorjax."):
        found.setdefault(info.name.rsplit(".", 1)[1], []).append(info.name)
    return found


MODULES = _modules()


def _defined() -> set[str]:
    """Every name a module of the package, or a class in one, defines."""
    names = set(MODULES)
    for full in (f for fulls in MODULES.values() for f in fulls):
        if full.endswith("__main__"):  # running it is the command line
            continue
        module = importlib.import_module(full)
        names.update(vars(module))
        names.update(n for v in vars(module).values() if isinstance(v, type) for n in vars(v))
    return names


DEFINED = _defined()
FILES = {path.name for path in (ROOT / "rotorjax").rglob("*.py")}
# The attributes of a result file (`rotorjax._model._dataset`), not names in the package.
FILE_ATTRIBUTES = {
    "rotorjax.fields",
    "rotorjax.type",
    "rotorjax.format",
    "rotorjax.format_version",
    "rotorjax.version",
    "rotorjax.numpy",
    "rotorjax.complex",
}


def _resolve(dotted: str) -> bool:
    """Whether `dotted` names a module, or an attribute path of a module."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        # Only the imported package's own modules: an editable install of another
        # checkout may still serve a module that this one removed.
        if not Path(obj.__file__).resolve().is_relative_to(PACKAGE):
            return False
        for name in parts[cut:]:
            # A dataclass field with no class default (an eqx.Module's) is still a name.
            fields = getattr(obj, "__dataclass_fields__", {})
            if name in fields and not hasattr(obj, name):
                return True
            if not hasattr(obj, name):
                return False
            obj = getattr(obj, name)
        return True
    return False


def _private(reference: str) -> bool:
    module, _, rest = reference.partition(".")
    # A module of that name anywhere in the package (`_verdict` is `_identify._verdict`).
    return any(_resolve(f"{full}.{rest}") for full in MODULES.get(module, ()))


def stale_references(text: str) -> list[str]:
    """The citations in `text` that name nothing."""
    stale = [d for d in DOTTED.findall(text) if d not in FILE_ATTRIBUTES and not _resolve(d)]
    for reference in PRIVATE.findall(text):
        if reference.endswith(".py"):  # a file named alone: some module of the package
            if reference not in FILES:
                stale.append(reference)
        elif not _private(reference):
            stale.append(reference)
    stale += [name for name in BARE.findall(text) if name not in DEFINED]
    stale += [p for p in PATH.findall(text) if not (ROOT / p).exists()]
    return stale


def test_the_check_finds_a_stale_citation():
    """The patterns catch what a rename leaves (an old module, a removed function), and
    pass what exists."""
    text = (
        "`rotorjax._fe_stator` `rotorjax.simulate(...)` `rotorjax._integrate._solve.no_such` "
        "`rotorjax._deprecate` "
        "`_verdict.noise_level` `_verdict.no_such` `_encode_law` `_record_period()` "
        "rotorjax/_vector_field.py rotorjax/_io.py"
    )
    assert stale_references(text) == [
        "rotorjax._fe_stator",
        "rotorjax._integrate._solve.no_such",
        "rotorjax._deprecate",
        "_verdict.no_such",
        "_encode_law",
        "_record_period",
        "rotorjax/_vector_field.py",
    ]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_cited_name_resolves(path):
    assert stale_references(path.read_text()) == []
