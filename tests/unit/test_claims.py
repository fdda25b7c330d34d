"""The claims table follows the metrics: a claim holds only when every seed's numbers say so."""

import copy

from conftest import PARAMS
from dpmpbkit.analysis.claims import evaluate_claims, render_markdown, render_verdicts
from dpmpbkit.multiseed import BEGIN, END, write_claims

from dpmpbkit.names import cost_variant_run, wrong_pb_run

WRONG = PARAMS.push.wrong_pb_states_deg
BASE, CU10, CF1 = cost_variant_run(0, 3), cost_variant_run(0, 10), cost_variant_run(1, 3)


def run(ez_proposed=0.2, ez_none=0.35):
    control = {name: {"E_z": 0.4, "E_z_std": 0.01, "E_f": 100.0, "falls": 0, "trials": 5}
               for name in ("pd1", "pd2", "pd_tuned", "random", "gradual", *(wrong_pb_run(*s) for s in WRONG))}
    control["none"] = {"E_z": ez_none, "E_z_std": 0.01, "E_f": 100.0, "trials": 5}
    control["proposed"] = {"E_z": ez_proposed, "E_z_std": 0.01, "E_f": 100.0, "trials": 5}
    control[BASE] = {"E_z": ez_proposed, "E_z_std": 0.01, "E_f": 100.0, "E_f_std": 5.0, "trials": 5}
    control[CF1] = {"E_z": ez_proposed, "E_z_std": 0.01, "E_f": 70.0, "E_f_std": 5.0, "trials": 5}
    control[CU10] = {"E_z": 0.3, "E_z_std": 0.01, "E_f": 90.0, "trials": 5}
    return {
        "collect": {"random": {"command_step_growth": 1.0, "command_step_modulation": 0.3},
                    "gradual": {"command_step_growth": 2.5, "command_step_modulation": 0.3},
                    "proposed": {"command_step_growth": 2.6, "command_step_modulation": 0.7}},
        "pb": {"random": {"procrustes_disparity": 0.6}, "gradual": {"procrustes_disparity": 0.4},
               "proposed": {"procrustes_disparity": 0.2}},
        "online": {m: {"a": {"state_error_deg": e}} for m, e in (("random", 5), ("gradual", 3), ("proposed", 1))},
        "control": control,
    }


def verdicts(runs):
    return {r.claim.split()[0]: r.verdict for r in evaluate_claims(runs, WRONG)}


def test_claims_hold_when_the_numbers_say_so():
    v = verdicts([run(), run()])
    for c in ("C1", "C2", "C3", "C4", "C6", "C7", "C8", "C9"):
        assert v[c] == "holds (2/2 seeds)", c
    assert v["C10"] == "not measured"


def test_shoe_claim_needs_every_part():
    push = {"none": {"E_z": 0.35, "E_z_std": 0.01, "trials": 5}, "proposed": {"E_z": 0.30, "E_z_std": 0.01, "trials": 5}}
    shoes = {"silhouette_by_shoe": 0.5,
             "online": {"Soft-Pink_U": {"dist_to_matching_trained_pb": 0.1, "start_dist_to_matching_trained_pb": 1.0},
                        "Hard-White_Z": {"nearest_shoe": "Hard-Bare"}},
             "pushes": {"Hard-Bare_Z": push, "Soft-Pink_Z": push}}
    assert verdicts([dict(run(), shoes=shoes)])["C10"] == "holds"
    worse = copy.deepcopy(shoes)
    worse["online"]["Hard-White_Z"]["nearest_shoe"] = "Soft-Pink"
    assert verdicts([dict(run(), shoes=worse)])["C10"] == "does not hold"


def test_one_contrary_seed_breaks_a_claim():
    bad = run(ez_proposed=0.5)
    v = verdicts([run(), bad])
    assert v["C4"] == "does not hold (1/2 seeds)"
    close = run(ez_proposed=0.345)  # below None, but inside the trial-to-trial spread
    assert verdicts([close])["C4"] == "does not hold"
    swapped = copy.deepcopy(run())
    swapped["pb"]["proposed"]["procrustes_disparity"] = 0.9
    assert verdicts([swapped])["C2"] == "does not hold"


def test_table_is_written_into_the_readme_block(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{BEGIN}\nold table\n{END}\nrest\n")
    text = write_claims({0: run(), 1: run()}, WRONG, tmp_path / "claims.md", readme)
    body = readme.read_text()
    assert "old table" not in body and body.endswith("rest\n")
    assert render_verdicts(evaluate_claims([run(), run()], WRONG), [0, 1]) in body
    assert "seeds 0, 1" in render_markdown(evaluate_claims([run()], WRONG), [0, 1])


def test_generalisation_claim_per_design():
    good = {"mean_ratio": 0.7, "worst_ratio": 0.9, "states_worse_than_none": 0, "states_better_than_none": 30,
            "falls": 0, "states": 35}
    bad = dict(good, states_worse_than_none=3)
    summary = {"summary": {"paper_online": bad, "ours_online": good}}
    rows = [r for r in evaluate_claims([dict(run(), generalisation=summary)], WRONG) if r.claim.startswith("C12")]
    assert [(r.claim.split(",")[2].split(")")[0].strip(), r.verdict) for r in rows] == [("paper design", "does not hold"),
                                                                        ("ours design", "holds")]
    missing = [r for r in evaluate_claims([run()], WRONG) if r.claim.startswith("C12")]
    assert missing and all(r.verdict == "not measured" for r in missing)


def test_claims_no_run_rebuilds_the_table_from_the_kept_seed_files(tmp_path, monkeypatch):
    """`claims --no-run` needs nothing but the committed metric files; the README stays as it is."""
    import shutil

    from conftest import ROOT
    from dpmpbkit.cli import main

    shutil.copytree(ROOT / "metrics", tmp_path / "metrics")
    shutil.copy(ROOT / "params.yaml", tmp_path / "params.yaml")
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{BEGIN}\nold table\n{END}\n")
    (tmp_path / "metrics/claims.md").unlink()
    monkeypatch.chdir(tmp_path)
    assert main(["claims", "--no-run", "--seeds", "0", "1", "2"]) == 0
    assert (tmp_path / "metrics/claims.md").read_text() == (ROOT / "metrics/claims.md").read_text()
    assert "old table" in readme.read_text()
    assert main(["claims", "--no-run", "--seeds", "0", "1", "2", "--update-readme"]) == 0
    assert "old table" not in readme.read_text() and "(seeds 0, 1, 2)" in readme.read_text()
    assert main(["claims", "--no-run", "--seeds", "0", "7"]) == 2  # seed 7 was never run


def test_an_experiments_metric_files_are_read_whole_from_its_commit(tmp_path):
    """dvc exp show leaves out list-valued metrics; the claims read the committed files instead."""
    import json
    import subprocess

    from dpmpbkit.multiseed import metric_files_at

    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(tmp_path)]
    subprocess.run(git + ["init", "-q"], check=True)
    (tmp_path / "metrics").mkdir()
    online = {"proposed": {"end_pb": [0.5, -1.25], "falls": 0}}
    (tmp_path / "metrics" / "online.json").write_text(json.dumps(online))
    subprocess.run(git + ["add", "metrics"], check=True)
    subprocess.run(git + ["commit", "-q", "-m", "seed-1"], check=True)
    rev = subprocess.run(git + ["rev-parse", "HEAD"], check=True, capture_output=True, text=True).stdout.strip()
    (tmp_path / "metrics" / "online.json").write_text("{}")  # the work tree differs: the commit counts
    assert metric_files_at(rev, tmp_path) == {"online": online}


def _myoleg_e9(ours_ratio: float, pd_ratio: float, worse: int = 0, falls: int = 0, gap_se: float = 0.02) -> dict:
    ours = {"mean_ratio": ours_ratio, "worst_ratio": 1.0, "states_worse_than_none": worse, "states_better_than_none": 20,
            "falls": falls, "states": 25, "mean_ratio_minus_pd": ours_ratio - pd_ratio, "mean_ratio_minus_pd_se": gap_se}
    pd = dict(ours, mean_ratio=pd_ratio, mean_ratio_minus_pd=0.0)
    return {"summary": {"ours_online": ours, "pd_tuned": pd}}


def test_the_claims_on_myoleg_are_their_own_rows_and_c13_asks_for_a_clear_win_over_the_pd():
    """E11: C4-C9 and C12 again from myoleg_*.json (rows E11/C...), and C13 (ours)."""
    wrong_myoleg = ((-5.0, -1.0), (5.0, 1.0))
    myoleg = run(ez_proposed=0.2, ez_none=0.35)["control"]
    for spine, offset in WRONG:  # MyoLeg's own wrong states (read off the run names)
        myoleg[wrong_pb_run(*wrong_myoleg[WRONG.index((spine, offset))])] = myoleg.pop(wrong_pb_run(spine, offset))
    rows = {r.claim.split()[0]: r.verdict for r in evaluate_claims(
        [dict(run(), myoleg_control=myoleg, myoleg_generalisation=_myoleg_e9(0.6, 0.7))], WRONG)}
    assert rows["E11/C4"] == "holds" and rows["E11/C7"] == "holds" and rows["E11/C12"] == "holds"
    assert rows["C13"] == "holds" and rows["C4"] == "holds"

    def c13(**kw):
        e9 = _myoleg_e9(**kw)
        return {r.claim.split()[0]: r.verdict for r in evaluate_claims(
            [dict(run(), myoleg_control=myoleg, myoleg_generalisation=e9)], WRONG)}["C13"]

    assert c13(ours_ratio=0.68, pd_ratio=0.7) == "does not hold"  # inside two standard errors
    assert c13(ours_ratio=0.6, pd_ratio=0.7, worse=1) == "does not hold"
    assert c13(ours_ratio=0.6, pd_ratio=0.7, falls=1) == "does not hold"
    assert c13(ours_ratio=0.8, pd_ratio=0.7) == "does not hold"
    unmeasured = {r.claim.split()[0]: r.verdict for r in evaluate_claims([run()], WRONG)}
    assert unmeasured["C13"] == "not measured" and "E11/C4" not in unmeasured


def test_c1_to_c3_on_myoleg_come_from_its_own_files_only():
    """E11/C1-C3 from myoleg_collect, myoleg_pb and myoleg_online: measured only when all three
    are there, and their verdict follows MyoLeg's numbers, not ours."""
    ours = run()
    myoleg = {f"myoleg_{name}": copy.deepcopy(ours[name]) for name in ("collect", "pb", "online")}
    myoleg["myoleg_pb"]["proposed"]["procrustes_disparity"] = 0.9  # MyoLeg's Proposed PBs: the most distorted
    rows = {r.claim.split()[0]: r.verdict for r in evaluate_claims([dict(ours, **myoleg)], WRONG)}
    assert rows["C2"] == "holds" and rows["E11/C2"] == "does not hold"
    assert rows["E11/C1"] == "holds" and rows["E11/C3"] == "holds"
    partial = {k: v for k, v in myoleg.items() if k != "myoleg_online"}
    rows = {r.claim.split()[0] for r in evaluate_claims([dict(ours, **partial)], WRONG)}
    assert "E11/C1" not in rows and "C1" in rows


def test_claims_stages_keep_only_the_metric_files_those_stages_write():
    import pytest

    from conftest import ROOT
    from dpmpbkit.multiseed import stage_metric_files

    assert stage_metric_files(["myoleg_push", "myoleg_generalisation"], ROOT / "dvc.yaml") == [
        "myoleg_control", "myoleg_generalisation"]
    assert stage_metric_files(["myoleg_pb_map", "myoleg_online"], ROOT / "dvc.yaml") == [
        "myoleg_pb", "myoleg_online"]
    with pytest.raises(ValueError, match="no such stage"):
        stage_metric_files(["myoleg_pushh"], ROOT / "dvc.yaml")
    with pytest.raises(ValueError, match="none of them writes"):
        stage_metric_files(["render"], ROOT / "dvc.yaml")
