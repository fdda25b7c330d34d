"""A sweep's variants: the product of the -S values, named by the keys that vary, as folder names."""

import pytest

from dpmpbkit.sweep import parse_settings, tasks_of


def test_variants_are_the_product_named_by_the_keys_that_vary():
    settings = parse_settings(["control.n_epoch=1,3", "generalisation.online_pb_prior={ours: 0},{ours: 0.02}",
                               "generalisation.trials=2"])
    tasks = tasks_of(settings, [0, 1])
    assert len(tasks) == 8 and {t.seed for t in tasks} == {0, 1}
    assert sorted({t.variant for t in tasks}) == [
        "control.n_epoch=1,generalisation.online_pb_prior=ours_0",
        "control.n_epoch=1,generalisation.online_pb_prior=ours_0.02",
        "control.n_epoch=3,generalisation.online_pb_prior=ours_0",
        "control.n_epoch=3,generalisation.online_pb_prior=ours_0.02"]
    assert all(dict(t.values)["generalisation.trials"] == 2 for t in tasks)  # in every variant, not in its name
    assert dict(tasks[0].values)["generalisation.online_pb_prior"] == {"ours": 0}


def test_one_valued_settings_name_the_variant_and_clashing_names_are_refused():
    assert [t.variant for t in tasks_of(parse_settings(["a.b=[1, 2]"]), [0])] == ["a.b=1,2"]
    with pytest.raises(ValueError, match="share the folder name"):
        tasks_of(parse_settings(["a.b=x/y,x_y"]), [0])
