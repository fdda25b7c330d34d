"""The reproduction check finds every moved number, moved figure and changed verdict."""

import json

import pytest

from dpmpbkit.verify import verify

WRONG = [(-5.0, -0.5), (5.0, 0.5)]


@pytest.fixture
def repo(results_repo):
    return results_repo


def _edit(repo, name, change):
    path = repo / "metrics" / f"{name}.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


def test_an_unchanged_tree_passes_with_every_value_equal(repo):
    report = verify(repo, "HEAD", WRONG)
    assert report.files_compared >= 8 and report.numbers_compared > 1000
    assert not report.changes and not report.figures_moved and report.ok(0.0)


def test_small_moves_pass_within_the_tolerance_and_large_ones_fail(repo):
    _edit(repo, "control", lambda d: d["proposed"].update(E_z=d["proposed"]["E_z"] * 1.01))
    report = verify(repo, "HEAD", WRONG)
    assert [c.where for c in report.changes] == ["control.json.proposed.E_z"]
    assert report.ok(0.05) and not report.ok(0.0)
    _edit(repo, "control", lambda d: d["none"].update(E_z=d["none"]["E_z"] * 2))
    assert not verify(repo, "HEAD", WRONG).ok(0.05)


def test_a_changed_claim_verdict_fails_whatever_the_tolerance(repo):
    # C4: E_z(Proposed) clearly below None; make Proposed worse than None
    _edit(repo, "control", lambda d: d["proposed"].update(E_z=d["none"]["E_z"] * 1.5))
    report = verify(repo, "HEAD", WRONG)
    assert any(claim == "C4" for claim, _, _ in report.verdicts_changed)
    assert not report.ok(10.0)


def test_moved_figures_and_missing_files_are_named(repo):
    (repo / "figures/sim_pb.png").write_bytes((repo / "figures/sim_pb_map.png").read_bytes())  # another image
    (repo / "metrics/pb.json").unlink()
    report = verify(repo, "HEAD", WRONG)
    assert report.figures_moved == ["figures/sim_pb.png"]
    assert report.missing == ["metrics/pb.json"] and not report.ok(1.0)


def test_the_last_line_says_what_to_conclude(repo):
    from dpmpbkit.verify import render

    assert render(verify(repo, "HEAD", WRONG), None, "HEAD").splitlines()[-1] == "reproduced: byte-identical"
    _edit(repo, "control", lambda d: d["proposed"].update(E_z=d["proposed"]["E_z"] * 1.01))
    moved = verify(repo, "HEAD", WRONG)
    assert moved.ok() and moved.verdict().startswith("reproduced: 1 values moved, 0 figures changed, no verdict changed")
    assert moved.verdict(0.001).startswith("FAILED: 1 value(s) moved beyond --rtol")
    _edit(repo, "control", lambda d: d["proposed"].update(E_z=d["none"]["E_z"] * 1.5))
    assert verify(repo, "HEAD", WRONG).verdict().startswith("FAILED: verdict of C4")
    (repo / "metrics/pb.json").unlink()
    assert verify(repo, "HEAD", WRONG).verdict() == "FAILED: metrics/pb.json missing"
