"""The packages' layers: imports point one way (benchmarks > comparisons > fem > lumped > base), no
private name is imported across packages (tests included), base imports nothing of the project, and
the lumped model loads none of the FE's, the renderer's or the cluster's dependencies (a user of the
lumped model need not install them)."""
import ast
import json
import subprocess
import sys

from helpers import ROOT

PACKAGES = ("base", "lumped", "fem", "comparisons")
#: what each package may not import (lazy imports in functions count)
FORBIDDEN = {"base": {"lumped", "fem", "comparisons"}, "lumped": {"fem", "comparisons"},
             "fem": {"comparisons"}}
FOLDERS = ("base", "lumped", "fem", "comparisons", "benchmarks", "tests", "examples")


def _sources():
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            if "__pycache__" not in path.parts:
                yield folder, path


def _module_of(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return parts[:-1] if parts[-1] == "__init__" else parts


def _imports(path, text=None):
    """``(module, names, line, bound name)`` of every import of the file (in functions too),
    relative ones resolved; ``text``: the file's source, if not read from ``path``."""
    tree = ast.parse(path.read_text() if text is None else text, filename=str(path))
    here = _module_of(path)
    package = here if path.name == "__init__.py" else here[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, (), node.lineno, alias.asname or alias.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            yield module, tuple(a.name for a in node.names), node.lineno, None


def _private(name):
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def test_imports_point_one_way():
    bad = []
    for folder, path in _sources():
        for module, _, line, _ in _imports(path):
            if module.split(".")[0] in FORBIDDEN.get(folder, ()):
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {module}")
    assert not bad, "\n".join(bad)


def test_no_private_name_is_imported_across_packages():
    bad = []
    for folder, path in _sources():
        tree = ast.parse(path.read_text())
        bound = set()  # names bound to another package's modules or objects
        for module, names, line, asname in _imports(path):
            top = module.split(".")[0]
            if top not in PACKAGES or top == folder:
                continue
            if any(_private(part) for part in module.split(".")):
                bad.append(f"{path.relative_to(ROOT)}:{line} imports the private module {module}")
            bad += [f"{path.relative_to(ROOT)}:{line} imports the private {module}.{n}"
                    for n in names if _private(n)]
            bound.update(n for n in names if n != "*")
            if asname:
                bound.add(asname)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in bound and _private(node.attr)):
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} uses the private "
                           f"{node.value.id}.{node.attr}")
    assert not bad, "\n".join(bad)


def test_one_progress_helper():
    """Progress bars come from :func:`base.progress.progress_bar` (tqdm on stderr, off the terminal
    and with --quiet/--json drawn nothing): no other module of the packages imports tqdm."""
    users = [str(path.relative_to(ROOT)) for folder, path in _sources() if folder in PACKAGES
             for module, _, _, _ in _imports(path) if module.split(".")[0] == "tqdm"]
    assert users == ["base/progress.py"]


def test_the_import_reader_sees_lazy_and_relative_imports():
    """What the checks above read, on a made-up module of lumped/ that breaks both rules, and one of
    base/ that imports the model lazily."""
    text = ("from .keys import key_number\n"
            "def f():\n    import fem.solver\n    from comparisons.sweeps.store import _x\n")
    found = list(_imports(ROOT / "lumped" / "made_up.py", text))
    assert ("lumped.keys", ("key_number",), 1, None) in found
    assert ("fem.solver", (), 3, "fem") in found
    assert ("comparisons.sweeps.store", ("_x",), 4, None) in found
    found = list(_imports(ROOT / "base" / "made_up.py", "from .errors import InputError\n"
                                                      "def g():\n    from lumped import solver\n"))
    assert ("base.errors", ("InputError",), 1, None) in found
    assert ("lumped", ("solver",), 3, None) in found
    assert "lumped" in FORBIDDEN["base"] and "base" not in FORBIDDEN["lumped"]


def test_base_loads_nothing_of_the_project():
    """Every module of base/ imported (and the CLI convention run once) loads none of lumped, fem or
    comparisons, nor numpy or the FE's, the renderer's and the cluster's dependencies."""
    code = """
import importlib, json, pkgutil, sys
import base
for m in pkgutil.iter_modules(base.__path__):
    importlib.import_module("base." + m.name)
from base.cli import run_command
from base.errors import InputError
def bad(args):
    raise InputError("bad key")
assert run_command(bad, None) == 2
print(json.dumps(sorted(sys.modules)))
"""
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    loaded = {m.split(".")[0] for m in json.loads(p.stdout.strip().splitlines()[-1])}
    assert "base" in loaded
    assert not loaded & {"lumped", "fem", "comparisons", "numpy", "numba", "skfem", "pyvista", "dask"}, \
        sorted(loaded & {"lumped", "fem", "comparisons", "numpy", "numba", "skfem", "pyvista", "dask"})


def test_lumped_loads_no_dependency_of_the_fe_the_renderer_or_the_cluster():
    """``import lumped`` (every module of it) and ``python -m lumped run`` load neither fem nor
    comparisons, nor scikit-fem, meshio, h5py, pyvista, imageio or dask."""
    code = f"""
import importlib, json, pkgutil, sys
import lumped
for m in pkgutil.iter_modules(lumped.__path__):
    if m.name != "__main__":
        importlib.import_module("lumped." + m.name)
from lumped.cli import main
assert main(["run", {str(ROOT / "scenes" / "default.toml")!r}, "--json", "--set", "pulse.cycles=1"]) == 0
print(json.dumps(sorted(sys.modules)))
"""
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    loaded = {m.split(".")[0] for m in json.loads(p.stdout.strip().splitlines()[-1])}
    heavy = {"fem", "comparisons", "skfem", "meshio", "h5py", "pyvista", "vtk", "vtkmodules", "imageio",
             "imageio_ffmpeg", "dask", "distributed"}
    assert "lumped" in loaded  # it did load the model; a short run interpreted, without numba (issue 27)
    assert "numba" not in loaded
    assert not loaded & heavy, sorted(loaded & heavy)


def test_test_folders_shadow_no_package():
    """tests/lumped, tests/fem, tests/comparisons are not packages: ``import lumped`` is the real one."""
    import base
    import comparisons
    import fem
    import lumped

    for mod in (base, lumped, fem, comparisons):
        assert mod.__file__ == str(ROOT / mod.__name__ / "__init__.py")


def _module_graph():
    """``{module: {modules of the project it imports}}`` over base/, lumped/, fem/ and comparisons/
    (a ``from package import name`` that names a submodule counts as importing it)."""
    mods = {}
    for folder, path in _sources():
        if folder in PACKAGES:
            mods[".".join(_module_of(path))] = path
    graph = {m: set() for m in mods}
    for m, path in mods.items():
        for module, names, _, _ in _imports(path):
            for target in [module] + [f"{module}.{n}" for n in names]:
                if target in mods and target != m:
                    graph[m].add(target)
    return graph


def _cycle(graph):
    """One import cycle of ``graph`` as a list of modules, or None (depth-first search)."""
    state, stack = {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state and (found := visit(n)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m)):
            return found
    return None


def test_no_module_imports_itself_back():
    """Within a package too, imports point one way (lazy imports in functions count: a circle
    hidden in a function is still a circle); a package's ``__init__`` may re-export its modules."""
    graph = {m: {n for n in deps if not m.startswith(n + ".") and n != m.rsplit(".", 1)[0]}
             for m, deps in _module_graph().items()}
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]  # the search finds one


def test_fem_estimate_is_the_function_whatever_was_imported():
    import fem
    import fem.cost  # noqa: F401 (the cost module imported: fem.estimate stays the function)

    fem.prepare  # noqa: B018
    assert callable(fem.estimate) and fem.estimate.__module__ == "fem.plan"
