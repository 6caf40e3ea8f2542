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


def test_every_solver_kernel_cites_its_equations_or_says_what_it_sorts():
    from taichi_sph.solver import simulation
    source = Path(simulation.__file__).read_text(encoding="utf-8")
    tree = ast.parse(source)
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        for f in (n for n in cls.body if isinstance(n, ast.FunctionDef)):
            if any(ast.unparse(d) == "ti.kernel" for d in f.decorator_list):
                doc = ast.get_docstring(f) or ""
                assert doc, f"kernel {f.name} has no docstring"
                if f.name.startswith("water_") or f.name.startswith("walls_"):
                    assert "E" in doc and any(ch.isdigit() for ch in doc), f.name
