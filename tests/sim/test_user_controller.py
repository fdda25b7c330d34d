"""The README's example of a user-written controller runs as written, through the public API."""

import re

import pytest

from conftest import ROOT


def _readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- example:user-controller -->\s*```python\n(.*?)```", text, re.S)
    assert match, "README lost its user-controller example"
    return match.group(1)


def test_the_readme_user_controller_example_runs(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    namespace = {}
    exec(compile(_readme_example(), "README.md example", "exec"), namespace)
    metrics = namespace["metrics"]
    assert metrics["trials"] == 3 and metrics["falls"] == 0 and 0 < metrics["E_z"] < 1.0
    assert "E_z" in capsys.readouterr().out


def test_a_controller_missing_a_method_is_named():
    from dpmpbkit.loops import push_test
    from dpmpbkit.robot import BodyState, humanoid_kind
    from conftest import PARAMS

    class Mine:
        def reset(self, z_ref):
            pass

        def act(self, s):
            return 0.0

    with pytest.raises(TypeError, match=r"Mine is not a balance controller: it has no record\(\)"):
        push_test(humanoid_kind(PARAMS.robot, PARAMS.shoes), PARAMS.push, BodyState(0.0, 0.0, 0.0, "Hard-Bare"), Mine, 30.0, 1, 2, 0)
