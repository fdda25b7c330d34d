"""The package is layered: each folder one floor, imports only downward, no cycle, no long module."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "pipeline"))

from stage_imports import SRC, _imports_of_source, module_file  # noqa: E402

# floor of each top-level part of the package (the README's Layout): a module may import only its own
# floor's modules and lower floors.
FLOORS = {"config": 1, "io": 1, "seeding": 1, "names": 1, "machine": 1, "parallel": 1, "robot": 2, "study": 2.5, "data": 3, "control": 3, "model": 4,
          "analysis": 4, "loops": 5, "envs": 5, "stages": 6, "controllers": 5.5, "cli": 7, "bench": 7, "bench_rates": 7, "bench_kernels": 7, "bench_train": 7, "bench_sweep": 7, "bench_pin": 7, "multiseed": 7, "sweep": 7, "sweep_executors": 7, "sweep_settings": 7, "verify": 7, "cli_parser": 7, "cli_controllers": 7, "cli_checks": 7, "__main__": 7, "numerics": 1}


def modules():
    for path in sorted((SRC / "dpmpbkit").rglob("*.py")):
        parts = path.relative_to(SRC).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        yield name, path


def direct_imports(name, path):
    return _imports_of_source(path.read_text(), name, path.name == "__init__.py")


def part(name):
    return name.split(".")[1] if "." in name else None


def test_every_part_of_the_package_has_a_floor():
    for name, _ in modules():
        assert part(name) is None or part(name) in FLOORS, name


def test_imports_run_only_downward():
    for name, path in modules():
        here = part(name)
        if here is None:
            continue
        for target in direct_imports(name, path):
            there = part(target)
            if there is None or there == here:
                continue
            assert FLOORS[there] <= FLOORS[here], f"{name} (floor {FLOORS[here]}) imports {target} (floor {FLOORS[there]})"
            # two layers on one floor stay apart, except the floor-1 modules among themselves
            assert FLOORS[there] < FLOORS[here] or FLOORS[here] in (1, 7), f"{name} imports {target}, a layer beside it"


def test_no_import_cycle():
    graph = {name: {t for t in direct_imports(name, path) if module_file(t)} for name, path in modules()}
    for name in graph:  # a package's __init__ importing its own submodules is not a cycle
        graph[name] = {t for t in graph[name] if not t.startswith(name + ".")}
    state = {}

    def visit(node, trail):
        state[node] = "open"
        for nxt in graph.get(node, ()):
            assert state.get(nxt) != "open", "import cycle: " + " -> ".join(trail + [nxt])
            if nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for name in graph:
        if name not in state:
            visit(name, [name])


def test_no_module_over_350_lines():
    for name, path in modules():
        assert len(path.read_text().splitlines()) <= 350, name


def test_each_layer_exports_its_public_api():
    import importlib

    # analysis, like stages, is a package of modules imported by name (a stage depends on those it uses)
    for layer in ("robot", "control", "model", "loops"):
        package = importlib.import_module(f"dpmpbkit.{layer}")
        assert package.__all__ and all(hasattr(package, n) for n in package.__all__), layer
