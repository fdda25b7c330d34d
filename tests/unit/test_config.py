import copy
import subprocess
import sys

import pytest
import yaml

from dpmpbkit.config import ConfigError, design_settings, load_params, params_from_dict


def edited(params_dict, path, value=None, delete=False):
    data = copy.deepcopy(params_dict)
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node[k]
    if delete:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return data


def test_params_yaml_is_valid_and_typed(params):
    assert params.collect.steps_per_state == 300
    assert isinstance(params.robot.timestep_s, float)
    assert params.collect.spine_pitch_deg == (-5.0, 0.0, 5.0)
    assert params.shoes["Soft-Pink"].solref == (0.02, 1.0)
    assert params.control.n_step == 6 and params.online.n_thre == 50


def test_the_paper_designs_take_the_paper_sections_and_ours_its_own(params_dict):
    """One source for the paper's N^control_epoch and N^online_epoch: a change of control.n_epoch
    or online.n_epoch reaches E9's paper designs; ours keeps the values generalisation names."""
    params = params_from_dict(edited(edited(params_dict, "control.n_epoch", 5), "online.n_epoch", 2))
    g = params.generalisation
    control, online, prior = design_settings(g, g.designs["paper"].run, params.control, params.online)
    assert (control.n_epoch, online.n_epoch, prior) == (5, 2, 0.0)
    assert control.c_l == params.control.c_l and online.learning_rate == params.online.learning_rate
    control, online, prior = design_settings(g, g.designs["ours"].run, params.control, params.online)
    assert (control.n_epoch, online.n_epoch, prior) == (10, 10, 0.02)


@pytest.mark.parametrize(
    "path, value, message",
    [
        ("collect.stepz_per_state", 300, "collect.stepz_per_state: unknown key"),
        ("robot.noise.zmp_cm", 0.1, "robot.noise.zmp_cm: unknown key"),
        ("collect.steps_per_state", "300", "collect.steps_per_state: expected an integer"),
        ("collect.steps_per_state", 300.5, "collect.steps_per_state: expected an integer"),
        ("robot.timestep_s", True, "robot.timestep_s: expected a number"),
        ("collect.steps_per_state", -3, "collect.steps_per_state: must be >= 2"),
        ("collect.theta_min_rad", 0.5, "collect.theta_min_rad: must be < theta_max_rad"),
        ("robot.timestep_s", 0.01, "robot.timestep_s: must be in (0, 0.002]"),
        ("robot.noise.zmp_m", -1.0, "robot.noise.zmp_m: noise must be >= 0"),
        ("shoes.Soft-Pink.solref", [0.02], "shoes.Soft-Pink.solref: expected a list of 2 values"),
        ("shoes.Soft-Pink.friction", -1.0, "shoes.Soft-Pink.friction: must be > 0"),
        ("collect.methods", ["random", "brownian"], "collect.methods: unknown method 'brownian'"),
        ("collect.shoe", "Clogs", "collect.shoe: 'Clogs' is not in shoes"),
        ("online.momentum", 1.5, "online.momentum: must be in [0, 1)"),
        ("control_rate.periods_s", [0.1, 0.02, 0.01, 0.004], "control_rate.periods_s: the first period must be robot.control_period_s"),
        ("control_rate.periods_s", [0.2, 0.015, 0.02, 0.01], "control_rate.periods_s: 0.015 s is not a whole number of physics steps"),
        ("control_rate.train_epochs", [300], "control_rate.train_epochs: needs one value per period of periods_s"),
        ("control_rate.online_buffer_steps", [40, 152, None, None], "control_rate.online_buffer_steps: the first must be online.n_max"),
        ("control_rate.online_buffer_steps", [50, 1, None, None], "control_rate.online_buffer_steps: must be >= 2"),
        ("control_rate.online_buffer_steps", [50, 152, 100, None],
         "control_rate.online_buffer_steps: null exactly where train_epochs is null"),
        ("control_rate.train_epochs", [300, None, None, None],
         "control_rate.long_horizon_steps: null exactly where train_epochs is null"),
        ("control_rate.train_epochs", [300, 300, 0.5, None], "control_rate.train_epochs[2]: expected an integer"),
        ("train_runs.ours.open_loop_steps", -1, "train_runs.ours.open_loop_steps: must be >= 0"),
        ("train_runs.ours.open_loop_steps", 20, "train_runs.ours.open_loop_steps: must be < train.sequence_length"),
        ("shoe_experiment.online_tests", ["Soft-Pink/X"], "shoe_experiment.online_tests"),
        ("generalisation.online_epochs", {"ours": 10, "our": 10},
         "generalisation.online_epochs: names run 'our', which is no design's run"),
        ("generalisation.online_epochs.ours", 0, "generalisation.online_epochs: must be >= 1"),
        ("generalisation.online_pb_prior.ours", -0.1, "generalisation.online_pb_prior: must be >= 0"),
        ("generalisation.control_epochs", {"proposed_nopb": 3},
         "generalisation.control_epochs: names run 'proposed_nopb', which is no design's run"),
        ("generalisation.control_epochs.ours", 0, "generalisation.control_epochs: must be >= 1"),
        ("generalisation.designs.ours.fallback", "pd1", "generalisation.designs.ours.fallback: unknown fallback 'pd1'"),
        ("generalisation.designs.drawn.fallback", "pd_tuned",
         "generalisation.designs.drawn.fallback: a fallback needs the gate"),
        ("generalisation.designs.ours.members", ["ours", "ours_member1"],
         "generalisation.designs.ours.members: must be distinct runs other than run 'ours'"),
        ("generalisation.designs.ours.members", ["proposed"],
         "generalisation.designs.ours.members: 'proposed' must be a run of train_runs with the same data"),
        ("generalisation.designs.ours.members", ["ours_member3"],
         "generalisation.designs.ours.members: 'ours_member3' must be a run of train_runs"),
    ],
)
def test_bad_value_is_an_error_naming_the_key(params_dict, path, value, message):
    with pytest.raises(ConfigError) as info:
        params_from_dict(edited(params_dict, path, value))
    assert message in str(info.value)


def test_missing_key_is_an_error_naming_the_key(params_dict):
    with pytest.raises(ConfigError, match=r"control\.c_u: missing key"):
        params_from_dict(edited(params_dict, "control.c_u", delete=True))


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_params(tmp_path / "nope.yaml")


def test_bad_params_stop_the_cli_before_anything_is_written(params_dict, tmp_path):
    bad = tmp_path / "params.yaml"
    bad.write_text(yaml.safe_dump(edited(params_dict, "collect.n_cnt", 0)))
    out = tmp_path / "data" / "proposed.npz"
    result = subprocess.run(
        [sys.executable, "-m", "dpmpbkit", "collect", "proposed", "--params", str(bad), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2
    assert "collect.n_cnt: must be > 0" in result.stderr
    assert not out.exists() and not out.parent.exists()
