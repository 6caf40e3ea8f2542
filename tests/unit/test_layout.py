"""The import rules that keep the rooms apart (STYLE.md): config and scene never import
taichi, physics holds no fields or kernels, the solver never imports io or render, no layer
imports one above it or another package's private names, and modules and functions stay
small enough to read."""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "taichi_sph"


def _modules(folder):
    return sorted((PACKAGE / folder).rglob("*.py"))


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


# The layers, lowest first: a module may import its own package and the layers below it,
# never one above (the arrows run config → scene → solver → validation → driver → render →
# cli). io (files: the run folder, TOML, VTK, progress, where the reference data are) and
# the solver's core and physics import nothing of the package above them, so every layer
# may use them. validation sits below the driver, which evaluates a finished run; render
# above it, since the sandbox steps a simulation; the driver is handed the live video
# (``run_case(video=render.LiveVideo)``) instead of importing it. The sweep runs whole runs
# in processes of their own (taichi-sph validate): it reads configs and writes files only,
# and the benchmarks use its runner.
LAYERS = {"io": 0, "core": 0, "physics": 1, "config": 1, "scene": 2, "solver": 3,
          "diagnostics": 3, "validation": 4, "driver": 5, "render": 6, "sweep": 6,
          "bench": 7, "cli": 7,
          "api": 7, "__main__": 7, "__init__": 7}


def _package_of(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _imported_packages(path: Path):
    """(package, names imported from it, line) for each import of taichi_sph in ``path``."""
    rel = path.relative_to(PACKAGE).with_suffix("")
    here = ["taichi_sph", *rel.parts]
    if path.name == "__init__.py":
        here = here[:-1] + ["__init__"]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - node.level]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            targets = [module] if node.module or not node.level else \
                [f"{module}.{a.name}" for a in node.names]
            names = [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            targets, names = [a.name for a in node.names], []
        else:
            continue
        for target in targets:
            parts = target.split(".")
            if parts[0] == "taichi_sph" and len(parts) > 1:
                known = (PACKAGE / parts[1]).is_dir() or (PACKAGE / f"{parts[1]}.py").is_file()
                yield (parts[1] if known else "__init__"), names, node.lineno


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_a_layer_above_its_own(path):
    mine = _package_of(path)
    assert mine in LAYERS, f"{mine}: a package with no layer in LAYERS"
    for package, _, line in _imported_packages(path):
        if package == mine or package == "__init__":
            continue
        assert package in LAYERS, f"line {line}: taichi_sph.{package} has no layer"
        assert LAYERS[package] <= LAYERS[mine], (
            f"line {line}: {mine} (layer {LAYERS[mine]}) imports {package} (layer "
            f"{LAYERS[package]}), a layer above it")


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_reaches_into_another_packages_private_names(path):
    mine = _package_of(path)
    for package, names, line in _imported_packages(path):
        if package != mine:
            private = [n for n in names if n.startswith("_") and not n.endswith("__")]
            assert not private, f"line {line}: {private} of taichi_sph.{package}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_and_functions_stay_small_enough_to_read(path):
    """At most 500 lines a module (the Simulation's at most 300), 80 a function."""
    source = path.read_text(encoding="utf-8")
    limit = 300 if path.name == "simulation.py" else 500
    assert source.count("\n") <= limit, f"{source.count(chr(10))} lines"
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            assert length <= 80, f"{node.name}: {length} lines"


# the numerics keys that choose what the step compiles: decoded once, into the Plan
CHOICES = {"water_wall", "ghost_sampling", "wall_normal", "wall_tension", "wall_viscosity",
           "wall_artificial_viscosity", "wall_gradient", "wall_density_diffusion",
           "wall_continuity", "particle_shifting", "interface_stress", "stress_diffusion",
           "stress_diffusion_region", "density_diffusion", "laminar_viscosity", "kernel"}


@pytest.mark.parametrize("path", sorted((PACKAGE / "solver").glob("*.py")),
                         ids=lambda p: p.name)
def test_the_solver_takes_the_configs_choices_from_the_plan(path):
    """No solver module but the plan's builder reads a choice from ``numerics``: each is
    decoded once (solver/plan.py) and the phases read the Plan (issue 25)."""
    if path.name == "plan.py":
        return
    tree = ast.parse(path.read_text(encoding="utf-8"))
    reads = [node.attr for node in ast.walk(tree)
             if isinstance(node, ast.Attribute) and node.attr in CHOICES
             and isinstance(node.value, ast.Attribute) and node.value.attr == "numerics"]
    assert not reads, f"{path.name} reads numerics.{reads[0]}: take it from the Plan"
    aliases = [node.lineno for node in ast.walk(tree) if isinstance(node, ast.Assign)
               and isinstance(node.value, ast.Attribute) and node.value.attr == "numerics"]
    assert not aliases, f"{path.name}:{aliases[0]} names numerics: read its keys in full"
