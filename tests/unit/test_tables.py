"""Result tables: nested metrics as rows and columns, with units in the headers."""

from dpmpbkit.analysis.tables import table, unit_of


def test_units_come_from_the_metric_names():
    assert unit_of("E_z") == "m" and unit_of("E_f_std") == "N" and unit_of("state_error_deg") == "deg"
    assert unit_of("falls") == "" and unit_of("pushes.none.E_z") == "m"


def test_nested_metrics_become_rows_and_dotted_columns():
    metrics = {"none": {"E_z": 0.35933, "falls": 0, "pb": [1.0, -2.5]},
               "proposed": {"E_z": 0.28261, "falls": 1, "extra": {"held": True}}}
    t = table(metrics, index="controller", digits=3)
    assert t.header() == ["controller", "E_z [m]", "falls", "pb", "extra.held"]
    assert t.body() == [["none", "0.359", "0", "(1, -2.5)", ""], ["proposed", "0.283", "1", "", "yes"]]
    md = t._repr_markdown_().splitlines()
    assert md[0] == "| controller | E_z [m] | falls | pb | extra.held |" and len(md) == 4
    assert str(t).splitlines()[2].startswith("none ")


def test_depth_two_labels_rows_by_both_keys():
    t = table({"random": {"-5_0.5": {"falls": 0}, "5_-0.5": {"falls": 2}}}, depth=2)
    assert [label for label, _ in t.rows] == ["random / -5_0.5", "random / 5_-0.5"]
