"""The import rules that keep the rooms apart (STYLE.md): config and scene never import
taichi, physics holds no fields or kernels, the solver never imports io or render."""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "taichi_sph"


def _modules(folder):
    return sorted((PACKAGE / folder).glob("*.py"))


def _imports(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            names.add(("." * node.level) + (node.module or ""))
    return names, tree


@pytest.mark.parametrize("path", _modules("config") + _modules("scene") + _modules("validation")
                         + _modules("io"), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_taichi_where_configs_are_read_and_results_written(path):
    names, _ = _imports(path)
    assert not any(n == "taichi" or n.startswith("taichi.") for n in names)


@pytest.mark.parametrize("path", _modules("physics"), ids=lambda p: p.name)
def test_physics_holds_pure_funcs_only(path):
    _, tree = _imports(path)
    source = path.read_text(encoding="utf-8")
    assert "ti.kernel" not in source and ".field(" not in source
    funcs = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
    for f in funcs:
        assert any(ast.unparse(d) == "ti.func" for d in f.decorator_list), f.name
        assert ast.get_docstring(f), f"{f.name} has no docstring"


@pytest.mark.parametrize("path", _modules("solver"), ids=lambda p: p.name)
def test_solver_knows_no_files_or_pixels(path):
    names, _ = _imports(path)
    assert not any(".io" in n or ".render" in n or n.startswith(("taichi_sph.io", "taichi_sph.render"))
                   for n in names)


def _solver_passes():
    """(module, function) for every pass of a phase: a ti.func of a solver class whose last
    argument is the step's gate ``go``."""
    for path in _modules("solver"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
            for f in (n for n in cls.body if isinstance(n, ast.FunctionDef)):
                args = [a.arg for a in f.args.args]
                if args[0] == "self" and args[-1] == "go" and "checks" not in path.name \
                        and not f.name.startswith("_"):
                    yield path.name, f


@pytest.mark.parametrize("module, func", list(_solver_passes()),
                         ids=lambda x: x if isinstance(x, str) else x.name)
def test_every_pass_of_a_phase_cites_its_equations(module, func):
    doc = ast.get_docstring(func) or ""
    assert doc, f"{module}: pass {func.name} has no docstring"
    if module in ("water.py", "soil.py"):
        assert "E" in doc and any(ch.isdigit() for ch in doc), func.name


def test_the_solver_passes_are_found():
    names = {f.name for _, f in _solver_passes()}
    assert {"ghosts_from_water", "rates", "leapfrog", "ghosts_from_soil", "lift",
            "advance"} <= names
