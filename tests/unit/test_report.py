"""The report and the README: every number comes from the metric files (none typed into the
template's prose), an unknown reference names its key, the committed report and the README's
generated blocks are what the committed metrics render."""

import json

import pytest

from conftest import PARAMS, ROOT
from dpmpbkit.analysis.claims import evaluate_claims, read_metric_files, render_verdicts
from dpmpbkit.analysis.report import PAPER_NUMBERS, Metrics, ReportError, references, render, typed_numbers
from dpmpbkit.io import read_block
from dpmpbkit.stages import report

TEMPLATE = ROOT / "docs" / "report.template.md"


def rendered() -> str:
    return report.run(TEMPLATE, ROOT / "metrics", ROOT / "params.yaml", PARAMS.seed, PARAMS.push.wrong_pb_states_deg,
                      list(PARAMS.generalisation.designs), ROOT).text


def test_the_committed_report_is_what_the_committed_metrics_render():
    assert (ROOT / "docs" / "report.md").read_text() == rendered(), \
        "docs/report.md is stale: dvc repro -s report (or make repro) renders it again"


def test_no_decimal_number_is_typed_into_the_templates_prose():
    template = TEMPLATE.read_text()
    assert typed_numbers(template) == [], "type these as references into metrics/ or params.yaml"
    assert len(references(template)) > 100
    assert all(source.strip() for source in PAPER_NUMBERS.values())  # each allowed number cites its source


def test_the_typed_number_check_can_fail():
    text = ("E_z was 0.283 m ({{ control/none/E_z | .3f }}), DVC 3.67.1, `0.5 s` in code, the paper's 0.674,\n"
            "```\nx = 0.125\n```\n![fig](../figures/v1.5.png) and 12 trials")
    assert typed_numbers(text) == ["0.283"]


def test_an_unknown_reference_or_table_names_what_is_missing(tmp_path):
    (tmp_path / "control.json").write_text(json.dumps({"none": {"E_z": 0.36, "runs": [1, 2]}}))
    metrics = Metrics(tmp_path)
    assert render("{{ control/none/E_z | .2f }} and {{ control/none/runs/1 }}", metrics, {}) == "0.36 and 2"
    assert render("{{ control/none/E_z / control/none/E_z | .0% }}", metrics, {}) == "100%"
    for text, says in (("{{ control/none/E_zz }}", "has no key 'none/E_zz'"),
                       ("{{ push/none/E_z }}", "no metrics file"),
                       ("{{ control/none }}", "is a dict, not a value"),
                       ("{{ table: nothing }}", "unknown table 'nothing'"),
                       ("{{ include: no/file.md }}", "no such file")):
        with pytest.raises(ReportError, match=says):
            render(text, metrics, {}, tmp_path)


def test_the_readme_is_short_and_its_generated_blocks_are_current():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    assert max(len(line) for line in text.splitlines() if not line.startswith("|")) <= 400
    runs = [read_metric_files(ROOT / "metrics")] + [read_metric_files(ROOT / "metrics" / "seeds" / f"seed-{s}")
                                                    for s in (1, 2)]
    assert read_block(text, "claims") == render_verdicts(evaluate_claims(runs, PARAMS.push.wrong_pb_states_deg),
                                                         [0, 1, 2]).strip()
    assert read_block(text, "run-times") == report.run_times_text(ROOT / "metrics").strip()


def test_every_committed_figure_fits_a_page_at_print_resolution():
    from PIL import Image

    from dpmpbkit.io import FIGURE_DPI, PAGE_WIDTH_IN

    figures = sorted((ROOT / "figures").glob("*.png"))
    assert len(figures) >= 12
    for path in figures:
        with Image.open(path) as image:
            dpi = image.info["dpi"][0]
            assert dpi >= FIGURE_DPI - 0.5 and image.width / dpi <= PAGE_WIDTH_IN + 0.01, (path.name, image.size, dpi)


def test_the_files_reusers_look_for_are_there():
    import tomllib

    assert "Apache License" in (ROOT / "LICENSE").read_text() and "Version 2.0" in (ROOT / "LICENSE").read_text()
    assert tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["license"] == "Apache-2.0"
    citation = (ROOT / "CITATION.cff").read_text()
    assert "10.1109/IROS47612.2022.9981051" in citation and "Kawaharazuka" in citation and "cff-version" in citation
    assert (ROOT / "CHANGELOG.md").read_text().startswith("# Changelog")


def test_an_ablation_table_gives_mean_and_se_over_seeds_and_names_the_gaps_beyond_two_se(tmp_path):
    folder = tmp_path / "ablations" / "toy"
    values = {"a=1": [1.0, 1.1, 0.9], "a=2": [2.0, 2.1, 1.9], "a=3": [1.05, 0.95, 1.2]}
    for variant, seeds in values.items():
        for s, v in enumerate(seeds):
            (folder / variant / f"seed-{s}").mkdir(parents=True)
            (folder / variant / f"seed-{s}" / "x.json").write_text(json.dumps({"e": v}))
    (folder / "manifest.json").write_text(json.dumps({
        "command": "python -m dpmpbkit sweep toy -S a=1,2,3", "report": ["x/e"],
        "variants": {v: [0, 1, 2] for v in values}}))
    text = report.ablations_table(tmp_path)
    assert "| a=2 | 3 | 2 ± 0.058 |" in text, text
    assert "Against `a=1`, beyond two standard errors over seeds: `a=2` higher on `x/e`." in text


def test_the_stage_budget_counts_a_worker_pool_at_its_cores_and_keeps_trainings_apart(tmp_path):
    (tmp_path / "pipeline_times.json").write_text(json.dumps({
        "cpu": "x", "jobs": 2, "wall_s": 600.0, "stage_cores": {"generalisation": 2},
        "stages_s": {"train@ours": 120.0, "myoleg_train@random": 60.0, "rate_model@15hz": 60.0,
                     "generalisation": 300.0, "push": 60.0}}))
    text = report.stage_budget_table(tmp_path)
    assert "| trainings (`train@…`, `myoleg_train@…`, `rate_model@…`) | 3 | 4.0 | 2.0 |" in text, text
    assert "| every other stage | 2 | 11.0 | 5.5 |" in text, text  # E9 300 s on 2 cores: 10 core-min
    assert "| all | 5 | 15.0 | 7.5 |" in text and "`generalisation` 2" in text, text
