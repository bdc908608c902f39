"""Conventions of the code base (in the style of python-control's kwargs_test.py): small
modules and functions, a docstring on every public function, every master scheme in the
requirement schema. Known exceptions are listed with the issue item that removes them;
nothing new may join them (fixing one only makes its entry stale: delete it then)."""

import ast
import importlib
import inspect
import json
import pkgutil
from pathlib import Path

import verifier
from verifier.requirements import schema_gen
from verifier.scenario import SCHEMES

ROOT = Path(verifier.__file__).resolve().parent
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80

#: modules over the limit, each with the issue item whose owner reshapes it
LONG_MODULES: dict[str, str] = {}
#: functions over the limit (module:function), each with the issue item whose owner
#: reshapes it
LONG_FUNCTIONS: dict[str, str] = {}


def _modules():
    return sorted(p for p in ROOT.rglob("*.py"))


def _sizes():
    long_modules, long_functions = {}, {}
    for path in _modules():
        rel = path.relative_to(ROOT).as_posix()
        text = path.read_text("utf-8")
        n = len(text.splitlines())
        if n > MAX_MODULE_LINES:
            long_modules[rel] = n
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    long_functions[f"{rel}:{node.name}"] = length
    return long_modules, long_functions


def test_no_module_over_500_lines_and_no_function_over_80():
    long_modules, long_functions = _sizes()
    assert set(long_modules) <= set(LONG_MODULES), (
        f"modules over {MAX_MODULE_LINES} lines: split them into modules named for what they "
        f"do: { {k: v for k, v in long_modules.items() if k not in LONG_MODULES} }")
    assert set(long_functions) <= set(LONG_FUNCTIONS), (
        f"functions over {MAX_FUNCTION_LINES} lines: "
        f"{ {k: v for k, v in long_functions.items() if k not in LONG_FUNCTIONS} }")


def _undocumented() -> dict[str, list[str]]:
    """Public functions and methods defined in each module without a docstring (a method
    inherits its base class's, as inspect.getdoc finds it)."""
    out: dict[str, list[str]] = {}
    for info in pkgutil.walk_packages(verifier.__path__, "verifier."):
        mod = importlib.import_module(info.name)
        for attr, obj in vars(mod).items():
            if attr.startswith("_") or getattr(obj, "__module__", None) != info.name:
                continue
            if inspect.isfunction(obj) and not inspect.getdoc(obj):
                out.setdefault(info.name, []).append(attr)
            elif inspect.isclass(obj):
                for name, f in vars(obj).items():
                    if not name.startswith("_") and inspect.isfunction(f) \
                            and not inspect.getdoc(getattr(obj, name)):
                        out.setdefault(info.name, []).append(f"{attr}.{name}")
    return out


def test_every_public_function_has_a_docstring():
    missing = _undocumented()
    assert not missing, (
        "public functions without a docstring (one to three lines: what it does, the "
        "arguments where not obvious, the unit of every physical quantity - SI inside): "
        f"{missing}")


def test_every_master_scheme_is_in_the_schema():
    doc = json.loads(schema_gen.path().read_text("utf-8"))
    assert doc["$defs"]["scenario"]["properties"]["scheme"]["enum"] == list(SCHEMES)
