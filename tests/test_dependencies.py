"""What the package imports, it declares; what it declares, the constraints file pins within
the declared range; the README's two commands and .ci/run install those pins.

A third-party module imported by ``src/`` must belong to a declared dependency; one that
belongs only to an optional extra (``dask``, ``data``, ``rl``) may be imported only inside a
function, so that the base install imports and runs without it, except in a module that is
the extra's own (:data:`EXTRA_MODULES`: imported by no other module of the package, but inside
a function)."""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "uavform"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PROJECT = PYPROJECT["project"]
# calls that import a module named by a string constant (sim/record.py's `_require`)
IMPORTING_CALLS = {"import_module", "_require"}
# modules that exist for an extra: they import it at the top level, and no other module imports them
# at its top level (sim/compiled.py imports the compiled kernels inside a function, once numba is found)
EXTRA_MODULES = {"src/uavform/rl/envs.py": "rl", "src/uavform/sim/compiled_kernels.py": "compiled"}


def requirements(group: str | None = None) -> list[Requirement]:
    """The base dependencies (``group`` None) or an extra's, the project's own extras expanded."""
    own = canonicalize_name(PROJECT["name"])
    listed = PROJECT["dependencies"] if group is None else PROJECT["optional-dependencies"][group]
    out = []
    for text in listed:
        req = Requirement(text)
        if canonicalize_name(req.name) == own:
            out += [r for extra in sorted(req.extras) for r in requirements(extra)]
        else:
            out.append(req)
    return out


BASE = {canonicalize_name(r.name) for r in requirements()}
EXTRAS = {group: {canonicalize_name(r.name) for r in requirements(group)}
          for group in PROJECT["optional-dependencies"]}


def _type_checking_only(node: ast.AST, parents: dict) -> bool:
    while node in parents:
        node = parents[node]
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return True
    return False


def _in_function(node: ast.AST, parents: dict) -> bool:
    while node in parents:
        node = parents[node]
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            return True
    return False


def third_party_imports() -> list[tuple[str, str, bool]]:
    """(top-level module, "file:line", imported inside a function) for every import of a
    module that is neither the standard library's nor uavform's, deferred ones included."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            elif (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
                  and isinstance(node.args[0].value, str)
                  and getattr(node.func, "id", getattr(node.func, "attr", None)) in IMPORTING_CALLS):
                names = [node.args[0].value]
            else:
                continue
            if _type_checking_only(node, parents):
                continue
            for name in names:
                top = name.split(".")[0]
                if top != "uavform" and top not in sys.stdlib_module_names:
                    found.append((top, f"{path.relative_to(ROOT)}:{node.lineno}", _in_function(node, parents)))
    return found


def test_the_import_walk_sees_top_level_deferred_and_by_name_imports():
    seen = {(module, where.split(":")[0], deferred) for module, where, deferred in third_party_imports()}
    assert ("numpy", "src/uavform/sim/loop.py", False) in seen
    assert ("PIL", "src/uavform/reporting/canvas.py", False) in seen
    assert ("dask", "src/uavform/sim/batch.py", True) in seen  # deferred
    assert ("xarray", "src/uavform/sim/record.py", True) in seen  # _require("xarray")


def test_every_imported_third_party_module_is_a_declared_dependency():
    dists = packages_distributions()
    undeclared, top_level_extras = [], []
    for module, where, deferred in third_party_imports():
        names = {canonicalize_name(d) for d in dists.get(module, [])}
        if not names:  # an extra the test install leaves out (vlm): its module is its distribution's name
            names = {canonicalize_name(module)} & {m for g, members in EXTRAS.items() if g != "test" for m in members}
        assert names, f"{where}: {module} is imported but installed by no distribution here nor named by an extra"
        if names & BASE:
            continue
        groups = sorted(g for g, members in EXTRAS.items() if names & members and g != "test")
        if not groups:
            undeclared.append(f"{where}: {module} ({', '.join(sorted(names))}) is not declared")
        elif not deferred and EXTRA_MODULES.get(where.split(":")[0]) not in groups:
            top_level_extras.append(f"{where}: {module} is in the extra {groups} but imported at the top level")
    assert not undeclared, "\n".join(undeclared)
    assert not top_level_extras, "\n".join(top_level_extras)


def test_every_declared_dependency_is_imported():
    dists = packages_distributions()
    imported = {canonicalize_name(d) for module, _, _ in third_party_imports() for d in dists.get(module, [])}
    assert sorted(BASE - imported) == []
    for group in ("dask", "data", "rl"):
        assert sorted(EXTRAS[group] - imported) == [], group


def test_the_modules_of_an_extra_are_imported_by_no_other_module():
    for module_file in EXTRA_MODULES:
        dotted = module_file.removeprefix("src/").removesuffix(".py").replace("/", ".")
        for path in sorted(SRC.rglob("*.py")):
            if str(path.relative_to(ROOT)) == module_file:
                continue
            tree = ast.parse(path.read_text(), str(path))
            parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
            for node in ast.walk(tree):
                if _in_function(node, parents):  # deferred: the base install imports the module without the extra
                    continue
                names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                         else [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
                         if isinstance(node, ast.ImportFrom) and node.module else [])
                assert dotted not in names, f"{path.relative_to(ROOT)}:{node.lineno} imports {dotted}"


def test_every_dependency_has_a_floor_and_the_constraints_pin_it_within_its_range():
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, version = line.split("==")
            pins[canonicalize_name(name)] = version.strip()
    declared = requirements() + [r for group in PROJECT["optional-dependencies"] for r in requirements(group)]
    for req in declared:
        name = canonicalize_name(req.name)
        assert name in pins, f"constraints.txt pins no version of {req.name}"
        assert req.specifier.contains(pins[name]), f"{req.name}: pinned {pins[name]} is outside {req.specifier}"
        # a floor, or no bound at all where another dependency chooses (pydantic pins pydantic-core)
        assert any(s.operator in (">=", "==") for s in req.specifier) or name == "pydantic-core", str(req)
    assert f"{PROJECT['name']}" not in pins  # the project itself is installed from the folder


def readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Two commands", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^    (python3 -m venv .*)$", section, flags=re.MULTILINE)


def test_the_readme_commands_and_ci_install_the_pinned_versions():
    main_job, tests = readme_commands()
    for command in (main_job, tests):
        assert " -c constraints.txt " in command, command
    assert "uavform compare" in main_job and tests.endswith(".venv/bin/python -m pytest -n 2")
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert tests in ci  # the README's test command, verbatim
    assert ".venv/bin/ruff check" in ci[ci.index(tests) + 1:]


def test_the_package_says_it_is_typed():
    assert (SRC / "py.typed").is_file()
    assert PYPROJECT["tool"]["hatch"]["build"]["targets"]["wheel"]["packages"] == ["src/uavform"]  # ships the folder whole
