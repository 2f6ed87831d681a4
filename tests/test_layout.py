"""The map of the code (docs/layout.md) matches the tree, and the module paths that the docs and the
docstrings name exist (a module moved or a function renamed leaves no stale reference behind)."""
import ast
import re

from helpers import ROOT

PACKAGES = ("base", "lumped", "fem", "comparisons")
#: Files whose text may name the packages' modules.
TEXTS = ("docs/*.md", "README.md", "examples/README.md", "examples/*.py", "benchmarks/*.py",
         "tests/**/*.py", *(f"{p}/**/*.py" for p in PACKAGES))
SUFFIXES = (".md", ".py", ".toml", ".csv", ".json", ".png", ".h5", ".xdmf", ".sqlite", ".txt", ".sh")


def layout_entries(text=None):
    """``[(path, line)]`` of the map: the indented block of docs/layout.md, one entry a line, its
    folder given by its indentation (two spaces a level) under the lines above it."""
    text = (ROOT / "docs" / "layout.md").read_text() if text is None else text
    out, stack = [], []
    for line in text.splitlines():
        if not line.startswith("    ") or not line.strip():
            continue
        depth, name = (len(line) - len(line.lstrip()) - 4) // 2, line.split()[0]
        stack = stack[:depth] + [name]
        out.append(("".join(stack), line.strip()))
    return out


def test_the_layout_reader_reads_a_nested_map():
    text = ("# x\n\n    a/          first\n      b.py      second\n      c/        third\n"
            "        d.py    x\n    e/  y\n")
    assert [p for p, _ in layout_entries(text)] == ["a/", "a/b.py", "a/c/", "a/c/d.py", "e/"]


def test_the_layout_map_matches_the_tree():
    """Every name in docs/layout.md exists, and every .py file and folder of the packages is named
    (one line each, with what it holds)."""
    entries = layout_entries()
    named = [p for p, _ in entries]
    missing = [p for p in named if not (ROOT / p).exists()]
    assert not missing, f"docs/layout.md names what does not exist: {missing}"
    assert len(named) == len(set(named)), "a path named twice"
    assert all(len(line.split()) >= 2 for _, line in entries), "an entry without what it holds"
    tree = set()
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*"):
            rel = path.relative_to(ROOT)
            if "__pycache__" in rel.parts or path.name.startswith("."):
                continue
            if path.suffix == ".py":
                tree.add(str(rel))
            elif path.is_dir():
                tree.add(f"{rel}/")
    unnamed = sorted(tree - set(named))
    assert not unnamed, f"docs/layout.md does not name: {unnamed}"
    for folder in ("scenes/", "examples/", "docs/", "benchmarks/", "tests/"):
        assert folder in named


def _top_level_names(path):
    """The names a module defines or imports at its top level (and, where it has a module
    ``__getattr__``, the string constants it may resolve)."""
    tree = ast.parse(path.read_text())
    names, lazy = set(), False
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
            lazy |= node.name == "__getattr__"
        elif isinstance(node, ast.Assign):
            for target in node.targets:
                names.update(n.id for n in ast.walk(target) if isinstance(n, ast.Name))
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
    if lazy or "__getattr__" in names:  # defined, or assigned (base.face.lazy_face)
        names.update(n.value for n in ast.walk(tree)
                     if isinstance(n, ast.Constant) and isinstance(n.value, str))
    return names


def _module_file(parts):
    base = ROOT.joinpath(*parts)
    for f in (base / "__init__.py", base.with_suffix(".py")):
        if f.exists():
            return f
    return None


def _unresolved(ref, scene_keys):
    """Why the dotted reference ``ref`` (``fem.refine.refined``) names nothing, or None."""
    if ref.endswith(SUFFIXES) or ref in scene_keys or ref.rsplit(".", 1)[0] in scene_keys:
        return None
    parts = ref.split(".")
    k = max(i for i in range(1, len(parts) + 1) if _module_file(parts[:i]) is not None)
    if k == len(parts):
        return None
    module = _module_file(parts[:k])
    if parts[k] not in _top_level_names(module) and _module_file(parts[:k + 1]) is None:
        return f"{'.'.join(parts[:k])} has no {parts[k]}"
    return None


def _prose(path):
    """What a file says in words: a Markdown file whole; of a Python file its docstrings and comments
    (its code's names are variables, a result named ``lumped`` say)."""
    text = path.read_text()
    if path.suffix != ".py":
        return text
    import io
    import tokenize

    tree = ast.parse(text)
    docs = [ast.get_docstring(n, clean=False) for n in ast.walk(tree)
            if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))]
    comments = [tok.string for tok in tokenize.generate_tokens(io.StringIO(text).readline)
                if tok.type == tokenize.COMMENT]
    return "\n".join([d for d in docs if d] + comments)


def stale_references(text, scene_keys, historical=()):
    """The module paths (dotted or slashed) of ``text`` that name nothing, but on a line that says
    it is about an old name (a word of ``historical``)."""
    dotted = re.compile(r"(?<![\w./-])((?:base|lumped|fem|comparisons)(?:\.[A-Za-z_]\w*)+)")
    slashed = re.compile(r"(?<![\w./-])((?:base|lumped|fem|comparisons)/[\w/]+\.py)\b")
    bad = []
    for line in text.splitlines():
        if any(word in line for word in historical):
            continue
        bad += [f"{m.group(1)} ({why})" for m in dotted.finditer(line)
                if (why := _unresolved(m.group(1), scene_keys))]
        bad += [f"{m.group(1)} (no such file)" for m in slashed.finditer(line)
                if not (ROOT / m.group(1)).exists()]
    return bad


def test_the_changelog_names_todays_modules():
    """CHANGELOG.md names modules by today's paths, but where a line says it is about an old name."""
    from fem.settings import SCENE_KEYS

    scene_keys = {f"{s}.{k}" for s, keys in SCENE_KEYS.items() for k in keys} | {"powder.hardening"}
    bad = stale_references((ROOT / "CHANGELOG.md").read_text(), scene_keys,
                           historical=("old name", "renamed", "then `", "superseded"))
    assert not bad, "\n".join(bad)
    assert stale_references("the cost (`fem/estimate.py`)", scene_keys) == ["fem/estimate.py (no such file)"]


def test_the_module_paths_the_docs_and_docstrings_name_exist():
    """``lumped.scene.with_overrides``, ``fem.refine``, ``comparisons.atlas.study:point_model``,
    ``base/outputs.py``: each names a module (and the top-level name of it) that exists; scene keys
    (``fem.elements_powder``) are not module paths."""
    from fem.settings import SCENE_KEYS

    scene_keys = {f"{s}.{k}" for s, keys in SCENE_KEYS.items() for k in keys} | {"powder.hardening"}
    dotted = re.compile(r"(?<![\w./-])((?:base|lumped|fem|comparisons)(?:\.[A-Za-z_]\w*)+)")
    slashed = re.compile(r"(?<![\w./-])((?:base|lumped|fem|comparisons)/[\w/]+\.py)\b")
    bad = set()
    for pattern in TEXTS:
        for path in ROOT.glob(pattern):
            if "__pycache__" in path.parts:
                continue
            text = _prose(path)
            for m in dotted.finditer(text):
                why = _unresolved(m.group(1), scene_keys)
                if why:
                    bad.add(f"{path.relative_to(ROOT)}: {m.group(1)} ({why})")
            for m in slashed.finditer(text):
                if not (ROOT / m.group(1)).exists():
                    bad.add(f"{path.relative_to(ROOT)}: {m.group(1)} (no such file)")
    assert not bad, "\n".join(sorted(bad))


def test_the_fem_keys_are_tabulated_once():
    """The ``[fem]`` keys have one home, docs/scenes.md's table (every key of
    :class:`fem.settings.FemSettings`, each once); the other pages link to it."""
    from fem.settings import KEYS

    homes = []
    for page in sorted((ROOT / "docs").glob("*.md")):
        rows = re.findall(r"^\| ((?:`\w+`(?:, )?)+) \|", page.read_text(), re.M)
        keys = [k for row in rows for k in re.findall(r"`(\w+)`", row)]
        if {"rest_tol", "hht_alpha", "output_every"} <= set(keys):
            homes.append((page.name, keys))
    assert [name for name, _ in homes] == ["scenes.md"], "the [fem] keys are tabulated on more pages"
    fem_keys = [k for k in homes[0][1] if k in KEYS]
    assert sorted(fem_keys) == sorted(KEYS), "docs/scenes.md's [fem] table and FemSettings differ"
