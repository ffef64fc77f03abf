"""The package's architecture, enforced by reading the imports (ast), lazy ones included.

Layers, lowest first; a module may import only from lower layers or from its own sub-package
(README "Layout"). The rules, each checked below:

* rank: no import from a higher (or same-rank, other) layer;
* third-party: the math core imports numpy only; OpenCV, trimesh and matplotlib only in
  ``imaging``; viser only in ``app``;
* no import cycle between modules;
* private names (``_x``) are not imported from another module;
* no source file over :data:`MAX_LINES` lines.
"""

from __future__ import annotations

import ast
import shutil
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "paraservo_viz"
MAX_LINES = 600

#: Rank of each layer: a sub-package, or a top-level module of the package.
RANKS = {
    "errors": 0,
    "version": 0,
    "console": 0.5,
    "outputs": 0.5,
    "inputs": 0.4,
    "core": 1,
    "sensors": 2,
    "control": 3,
    "robot": 3.5,
    "scenario": 3.75,
    "sim": 4,
    "studies": 4.5,
    "imaging": 5,
    "live": 6,
    "export": 6,
    "app": 7,
    "cli": 8,
    "__init__": 9,
    "__main__": 9,
}
#: Third-party packages each layer may import (standard library always allowed; other layers: numpy).
THIRD_PARTY = {
    "core": {"numpy"},
    "sensors": {"numpy"},
    "control": {"numpy"},
    "robot": {"numpy", "yourdfpy", "lxml"},  # lxml: the hardened URDF parse (yourdfpy's parser)
    "scenario": {"numpy", "yaml"},  # lazily: yaml (calibration files)
    "sim": {"numpy"},
    "studies": {"numpy", "dask", "distributed"},  # lazily: dask (studies/executors.py)
    "imaging": {"numpy", "cv2", "trimesh", "matplotlib"},
    "live": {"numpy"},
    "app": {"numpy", "viser"},
}
ANY_LAYER = {"numpy"}


def _modules(root: Path) -> dict[str, Path]:
    """Dotted module name (``paraservo_viz.core.se3``; a package is its ``__init__``) -> file."""
    out = {}
    for f in sorted(root.rglob("*.py")):
        parts = f.relative_to(root.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


def _layer(module: str) -> str:
    parts = module.split(".")
    return "__init__" if len(parts) == 1 else parts[1]


def _imports(module: str, path: Path, known: set[str]) -> list[tuple[int, str, tuple[str, ...]]]:
    """(line, imported module, names) for every import statement of a file, resolved to
    absolute names; ``from pkg import sub`` counts as importing the submodule ``pkg.sub``."""
    tree = ast.parse(path.read_text(), str(path))
    is_pkg = path.name == "__init__.py"
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.extend((node.lineno, a.name, ()) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base if is_pkg else base[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            names = tuple(a.name for a in node.names)
            subs = [n for n in names if f"{target}.{n}" in known]
            out.extend((node.lineno, f"{target}.{n}", ()) for n in subs)
            rest = tuple(n for n in names if n not in subs)
            if rest or not subs:
                out.append((node.lineno, target, rest))
    return out


def violations(root: Path = PACKAGE) -> list[str]:
    """Every broken rule in the package at ``root``, one line each (empty: all kept)."""
    mods = _modules(root)
    known = set(mods)
    pkg = root.name
    stdlib = set(sys.stdlib_module_names)
    problems: list[str] = []
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        rel = path.relative_to(root.parent)
        lines = len(path.read_text().splitlines())
        if lines > MAX_LINES:
            problems.append(f"{rel}: {lines} lines, over {MAX_LINES}")
        layer = _layer(mod)
        for line, target, names in _imports(mod, path, known):
            top = target.split(".")[0]
            where = f"{rel}:{line}"
            if top != pkg:
                if top in stdlib or top == "__future__":
                    continue
                if top not in THIRD_PARTY.get(layer, ANY_LAYER):
                    problems.append(f"{where}: layer {layer} imports {top}")
                continue
            dep = target if target in known else target.rsplit(".", 1)[0]
            if dep != mod:
                graph[mod].add(dep)
            other = _layer(dep)
            if other != layer and RANKS[other] >= RANKS[layer] and dep != pkg:
                problems.append(f"{where}: {layer} (rank {RANKS[layer]}) imports {dep} ({other}, rank {RANKS[other]})")
            if dep == pkg and layer != "__init__":
                problems.append(f"{where}: {mod} imports the top package {pkg} (import the module that has the name)")
            private = [n for n in names if n.startswith("_") and not n.startswith("__")]
            if private and dep != mod:
                problems.append(f"{where}: imports private {', '.join(private)} from {dep}")
    problems.extend(_cycles(graph))
    return problems


def _cycles(graph: dict[str, set[str]]) -> list[str]:
    """One line per import cycle found by depth-first search."""
    out, state, stack = [], {}, []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                out.append("import cycle: " + " -> ".join(stack[stack.index(d) :] + [d]))
            elif d not in state:
                visit(d)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    return out


def test_the_package_keeps_its_layers():
    assert violations() == []


def test_every_layer_is_known_and_documented():
    for sub in sorted(p for p in PACKAGE.iterdir() if (p / "__init__.py").exists()):
        assert sub.name in RANKS, f"sub-package {sub.name} has no rank"
        doc = ast.get_docstring(ast.parse((sub / "__init__.py").read_text()))
        assert doc and "May import" in doc, f"{sub.name}/__init__.py must say what it owns and may import"
    for f in PACKAGE.glob("*.py"):
        assert f.stem in RANKS, f"top-level module {f.name} has no rank"


def test_the_readme_layout_names_every_module_and_no_other():
    """README "Layout": each sub-package's row names all its modules (`name`); a name there that is
    not a module is one of the package's public names (a class or function: `Arm`, `make_sensor`)."""
    import importlib
    import re

    readme = (PACKAGE.parent / "README.md").read_text()
    table = readme[readme.index("| sub-package | what it owns") :]
    rows = {}
    for row in table[: table.index("\n\n")].splitlines()[2:]:
        cells = [c.strip() for c in row.strip("|").split("|")]
        m = re.fullmatch(r"`(\w+)/`", cells[0])
        if m:
            rows[m.group(1)] = set(re.findall(r"`(\w+)`", cells[1]))
    subs = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").exists() and p.name != "cli"}
    assert subs <= set(rows), f"sub-packages without a row: {sorted(subs - set(rows))}"
    for sub, named in rows.items():
        modules = {f.stem for f in (PACKAGE / sub).glob("*.py")} - {"__init__", "__main__"}
        assert not modules - named, f"{sub}/: modules the README does not name: {sorted(modules - named)}"
        for name in named - modules:
            found = any(hasattr(importlib.import_module(f"paraservo_viz.{sub}.{m}"), name) for m in sorted(modules))
            assert found, f"{sub}/: the README names `{name}`, which is neither a module nor a public name"


@pytest.mark.parametrize(
    "file, planted, words",
    [
        ("core/se3.py", "from ..app import ServoApp\n", "core (rank 1) imports paraservo_viz.app"),
        (
            "studies/batch.py",
            "def f():\n    from ..imaging.omni import render_image\n",
            "studies (rank 4.5) imports paraservo_viz.imaging.omni",
        ),
        ("core/lines.py", "import cv2\n", "layer core imports cv2"),
        ("live/session.py", "import viser\n", "layer live imports viser"),
        ("sim/simulator.py", "from .fast_path import _unused\n", "imports private _unused"),
        ("core/camera.py", "from .features import line_conic\n", "import cycle"),
        ("core/kernels.py", "x = 1\n" * 700, "lines, over 600"),
    ],
    ids=["upward", "lazy-upward", "cv2-in-core", "viser-in-live", "private-name", "cycle", "long-file"],
)
def test_a_planted_violation_is_caught(tmp_path, file, planted, words):
    """The check is not vacuous: each rule fails on a copy of the package with one bad line added
    (the copy without it is the package, which test_the_package_keeps_its_layers finds clean: every
    line found here names the file planted in)."""
    copy = tmp_path / PACKAGE.name
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    if "cycle" in words:  # with the planted camera -> features, features -> camera closes a cycle
        (copy / "core" / "features.py").write_text(
            (copy / "core" / "features.py").read_text() + "\nfrom .camera import ParaCatadioptricCamera\n"
        )
    target = copy / file
    target.write_text(target.read_text() + "\n" + planted)
    found = violations(copy)
    module = f"{PACKAGE.name}.{file.removesuffix('.py').replace('/', '.')}"
    assert any(words in v for v in found) and all(file in v or module in v for v in found), found
