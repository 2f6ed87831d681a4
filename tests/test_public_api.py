"""The public face of each package: a flat ``__all__`` of the functions a user calls, each with a
numpydoc docstring (Parameters, Returns, Examples) whose example runs and asserts its values
(doctest, from the repository root as the README's snippets run). ``import lumped`` stays light:
the names load their modules when first used (PEP 562)."""
import doctest
import importlib
import inspect
import re
import subprocess
import sys

import pytest

from helpers import ROOT

#: The packages whose ``__all__`` is the public face. comparisons' face is its study packages
#: (each with its own flat ``__all__``): a study and its main function share a name.
FACES = ("lumped", "fem", "comparisons.crosscheck", "comparisons.design", "comparisons.sweeps",
         "comparisons.atlas", "comparisons.stability", "comparisons.work_precision", "comparisons.claims")
PUBLIC = [(pkg, name) for pkg in FACES for name in importlib.import_module(pkg).__all__]
SECTIONS = ("Parameters", "Returns", "Examples")


def test_the_faces_are_flat_lists_of_functions():
    for pkg in FACES:
        names = importlib.import_module(pkg).__all__
        assert names and len(set(names)) == len(names), pkg
    assert ("lumped", "solve") in PUBLIC and ("fem", "run") in PUBLIC
    assert ("comparisons.crosscheck", "crosscheck") in PUBLIC
    comparisons = importlib.import_module("comparisons")
    for study in comparisons.__all__:
        assert inspect.ismodule(getattr(comparisons, study)), study


@pytest.mark.parametrize(("pkg", "name"), PUBLIC, ids=[f"{p}.{n}" for p, n in PUBLIC])
def test_public_name_documented(pkg, name):
    f = getattr(importlib.import_module(pkg), name)
    assert inspect.isfunction(f), f"{pkg}.{name} is not a function"
    doc = inspect.getdoc(f) or ""
    for section in SECTIONS:
        underline = "-" * len(section)
        assert re.search(rf"^{section}\n{underline}$", doc, re.M), f"{pkg}.{name}: no {section} section"
    params = [p for p in inspect.signature(f).parameters.values() if p.kind is not p.VAR_KEYWORD]
    listed = doc.split("Parameters\n----------", 1)[1].split("\nReturns\n", 1)[0]
    for p in params:  # every parameter has its entry ("a, b : float" lists several)
        entry = rf"^(\w+, )*{p.name}(, \w+)*( :|$)"
        assert re.search(entry, listed, re.M), f"{pkg}.{name}: parameter {p.name} undocumented"


@pytest.mark.parametrize(("pkg", "name"), PUBLIC, ids=[f"{p}.{n}" for p, n in PUBLIC])
def test_public_name_typed(pkg, name):
    # the type hints that mypy checks (pyproject.toml, [tool.mypy]; .ci/run)
    sig = inspect.signature(getattr(importlib.import_module(pkg), name))
    assert sig.return_annotation is not sig.empty, f"{pkg}.{name}: no return type"
    untyped = [p.name for p in sig.parameters.values() if p.annotation is p.empty]
    assert not untyped, f"{pkg}.{name}: parameters without a type: {untyped}"


@pytest.mark.parametrize(("pkg", "name"), PUBLIC, ids=[f"{p}.{n}" for p, n in PUBLIC])
def test_public_example_runs(pkg, name, monkeypatch):
    monkeypatch.chdir(ROOT)  # the examples read scenes/default.toml, as the README's do
    f = getattr(importlib.import_module(pkg), name)
    tests = doctest.DocTestFinder(recurse=False).find(f, f"{pkg}.{name}", globs={})
    assert tests and tests[0].examples, f"{pkg}.{name}: no example"
    assert any(ex.want.strip() for ex in tests[0].examples), f"{pkg}.{name}: the example asserts no value"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    out: list[str] = []
    for t in tests:
        runner.run(t, out=out.append)
    assert runner.failures == 0, "".join(out)


def test_import_stays_light():
    # the public names load their modules when first used: importing the packages loads no solver
    code = ("import sys, lumped, fem, comparisons\n"
            "heavy = ('lumped.solver', 'fem.plan', 'fem.scene_run', 'comparisons.crosscheck')\n"
            "print(sorted(m for m in heavy if m in sys.modules))\n"
            "lumped.solve\n"
            "print('lumped.solver' in sys.modules)")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert p.stdout.split() == ["[]", "True"], p.stdout


def test_ci_runs_the_readme_commands():
    # .ci/run is the README's two commands, word for word: the install and main job, then the checks
    # (the type check of this public face among them)
    readme = (ROOT / "README.md").read_text()
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line and line[0] not in "#cs"]
    assert ci == ['pip install -e ".[all,test]" && python -m comparisons crosscheck',
                  "ruff check . && mypy && python -m pytest -q"]
    for command in ci:
        assert f"\n    {command}\n" in readme, command


def test_readme_snippets_call_the_public_face():
    # one style: each Python snippet imports packages only and calls what their faces list
    readme = (ROOT / "README.md").read_text()
    snippets = re.findall(r"```python\n(.*?)```", readme, re.S)
    assert len(snippets) >= 3
    faces = {pkg: importlib.import_module(pkg).__all__ for pkg in FACES}
    for code in snippets:
        imports = [line for line in code.splitlines() if re.match(r"(import|from) ", line)]
        assert imports and all(re.fullmatch(r"import [\w.]+", line) for line in imports), imports
        for pkg, name in re.findall(r"\b((?:comparisons\.)?\w+)\.(\w+)\(", code):
            if pkg in faces:
                assert name in faces[pkg], f"README calls {pkg}.{name}, not in {pkg}.__all__"
