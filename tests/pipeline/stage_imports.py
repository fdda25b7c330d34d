"""Which package files a DVC stage really runs: every ``dpmpbkit`` import reachable from its
notebook (module level and inside functions), found by reading the source (AST)."""

from __future__ import annotations

import ast
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"
PACKAGE = "dpmpbkit"


def module_file(name: str) -> Path | None:
    """The file of module ``name`` (a package's __init__.py), or None if it is not ours."""
    base = SRC.joinpath(*name.split("."))
    if (base / "__init__.py").exists():
        return base / "__init__.py"
    if base.with_suffix(".py").exists():
        return base.with_suffix(".py")
    return None


def _imports_of_source(source: str, module: str, is_package: bool) -> set[str]:
    here = module.split(".") if is_package else module.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[: len(here) - (node.level - 1)]
                target = ".".join(base + (node.module.split(".") if node.module else []))
            else:
                target = node.module or ""
            candidates = [target] + [f"{target}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            candidates = [a.name for a in node.names]
        else:
            continue
        for c in candidates:
            if c.split(".")[0] == PACKAGE and module_file(c) is not None:
                found.add(c)
    return found


def closure(start: set[str]) -> set[str]:
    """Every package module imported, directly or not, from the modules ``start`` (with the
    __init__ of every package on the way, which Python runs too)."""
    seen, todo = set(), list(start)
    while todo:
        name = todo.pop()
        parts = name.split(".")
        for i in range(1, len(parts)):  # parent packages run their __init__ first
            parent = ".".join(parts[:i])
            if parent not in seen:
                todo.append(parent)
        if name in seen:
            continue
        seen.add(name)
        path = module_file(name)
        todo.extend(_imports_of_source(path.read_text(), name, path.name == "__init__.py"))
    return seen


def notebook_imports(notebook: Path) -> set[str]:
    doc = json.loads(notebook.read_text())
    code = "\n".join("".join(c["source"]) for c in doc["cells"] if c["cell_type"] == "code")
    code = "\n".join(line for line in code.splitlines() if not line.lstrip().startswith(("%", "!")))
    return _imports_of_source(code, "__notebook__", False)


BY_MODULE = ("stages", "analysis")  # layers listed module by module: each figure module serves a few stages


def required_deps(notebook: Path) -> set[str]:
    """dvc.yaml deps a stage running ``notebook`` needs: each module of a layer folder as its
    folder (but of ``BY_MODULE``'s layers as its file), each top-level module as its file."""
    deps = set()
    for name in closure(notebook_imports(notebook)):
        parts = name.split(".")
        layer = SRC / PACKAGE / parts[1] if len(parts) > 1 else None
        if layer is not None and layer.is_dir() and parts[1] not in BY_MODULE:
            deps.add(str(layer.relative_to(ROOT)))  # a layer: its whole folder
        else:
            deps.add(str(module_file(name).relative_to(ROOT)))  # a top-level or stage module: its file
    return deps
