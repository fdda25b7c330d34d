"""dvc.yaml lists, for each stage, exactly the package files it runs: its own stage module
and the layer folders it imports (found by reading the imports of its notebook, see
stage_imports.py), so editing one stage's module reruns that stage alone."""

import yaml

from conftest import ROOT
from stage_imports import closure, module_file, notebook_imports, required_deps


def stages():
    """(stage name, notebook, the src deps dvc.yaml lists) for every stage."""
    doc = yaml.safe_load((ROOT / "dvc.yaml").read_text())
    for name, stage in doc["stages"].items():
        body = stage.get("do", stage)
        deps = [d for d in body["deps"] if isinstance(d, str)]
        notebooks = [d for d in deps if d.startswith("notebooks/")]
        assert len(notebooks) == 1, name
        yield name, ROOT / notebooks[0], {d for d in deps if d.startswith("src/")}


def test_every_stage_lists_what_it_imports_and_nothing_else():
    for name, notebook, listed in stages():
        need = required_deps(notebook)
        assert not need - listed, f"dvc.yaml stage {name} misses {sorted(need - listed)}"
        assert not listed - need, f"dvc.yaml stage {name} lists {sorted(listed - need)}, which it does not import"


# Stage modules shared by several stages: E1's collection (three experiments, and E11 on MyoLeg),
# and every other experiment's on our robot and on MyoLeg (E11).
COLLECT = {"collect", "collect_shoes", "collect_drawn", "myoleg_collect", "myoleg_collect_drawn"}
SHARED = {"src/dpmpbkit/stages/e1_collect.py": COLLECT,
          "src/dpmpbkit/stages/e2_train.py": {"train", "myoleg_train"},
          "src/dpmpbkit/stages/e5_push.py": {"push", "myoleg_push"},
          "src/dpmpbkit/stages/e9_generalisation.py": {"generalisation", "myoleg_generalisation"},
          "src/dpmpbkit/stages/e1_summary.py": {"collect_summary", "myoleg_collect_summary"},
          "src/dpmpbkit/stages/e3_pb_map.py": {"pb_map", "myoleg_pb_map"},
          "src/dpmpbkit/stages/e4_online.py": {"online", "myoleg_online"},
          "src/dpmpbkit/stages/render_clips.py": {"render", "myoleg_render"}}


def test_each_stage_module_belongs_to_its_stage_only():
    owners = {}
    for name, _, listed in stages():
        for dep in listed:
            if dep.startswith("src/dpmpbkit/stages/") and not dep.endswith("__init__.py"):
                owners.setdefault(dep, set()).add(name)
    assert owners and all(len(v) == 1 or v == SHARED.get(dep) for dep, v in owners.items()), owners


def test_no_file_but_config_io_seeding_is_a_dep_of_every_stage():
    listed = [deps for _, _, deps in stages()]
    common = set.intersection(*listed) - {"src/dpmpbkit/__init__.py", "src/dpmpbkit/numerics.py",
                                          "src/dpmpbkit/stages/__init__.py"}
    analysis = {f"src/dpmpbkit/analysis/{m}.py" for m in ("__init__", "metrics", "pb_space", "tables")}
    assert common <= {"src/dpmpbkit/config", "src/dpmpbkit/io.py", "src/dpmpbkit/seeding.py",
                      "src/dpmpbkit/robot", "src/dpmpbkit/data.py"} | analysis, common


def test_a_figure_module_is_a_dep_of_the_stages_that_draw_with_it_only():
    owners = {}
    for name, _, listed in stages():
        for dep in listed:
            owners.setdefault(dep, set()).add(name)
    analysis = "src/dpmpbkit/analysis/"
    assert owners[analysis + "plotting_generalisation.py"] == {"generalisation", "myoleg_generalisation"}
    assert owners[analysis + "plotting_rate.py"] == {"control_rate"}
    assert owners[analysis + "clips.py"] == {"render", "myoleg_render"}
    assert owners[analysis + "plotting_myoleg.py"] == {"myoleg_body_changes"}
    assert owners[analysis + "claims.py"] == {"summary", "report"}
    assert owners[analysis + "report.py"] == {"report"}


def test_the_import_scan_sees_imports_inside_functions():
    # e2_train imports the plotting module only inside figures(): the scan must still see it
    assert "dpmpbkit.analysis.plotting" in closure({"dpmpbkit.stages.e2_train"})
    assert module_file("dpmpbkit.robot").name == "__init__.py"
    assert "dpmpbkit.stages.e5_push" in notebook_imports(ROOT / "notebooks/05_push.ipynb")
