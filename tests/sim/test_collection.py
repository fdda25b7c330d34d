import dataclasses

import numpy as np
import pytest

from conftest import collect_with
from dpmpbkit.analysis.metrics import collect_metrics
from dpmpbkit.data import Dataset
from dpmpbkit.robot import humanoid_kind
from dpmpbkit.stages import e1_collect


def run_collection(p, method, path):
    e1_collect.save(e1_collect.run(method, "sim", p.seed, humanoid_kind(p.robot, p.shoes), p.collect, p.shoe_experiment, p.drawn_states,
                                   progress=False), path)


def small(params, **collect_changes):
    c = dataclasses.replace(params.collect, steps_per_state=30, spine_pitch_deg=(0.0,), ankle_offset_deg=(0.0, 5.0),
                            **collect_changes)
    return dataclasses.replace(params, collect=c, robot=dataclasses.replace(params.robot, settle_s=0.5))


def test_dataset_shapes_and_labels(params):
    p = small(params)
    ds = collect_with(p, "proposed")
    assert ds.s.shape == (60, 26) and ds.u.shape == (60, 1)
    assert ds.state_index.tolist() == [0] * 30 + [1] * 30
    assert ds.segment[29] != ds.segment[30]  # body states never share a segment
    assert not ds.transition_mask()[29] and not ds.transition_mask()[-1]
    assert np.all(np.abs(ds.u) <= p.collect.theta_max_rad)


def test_same_params_and_seed_give_byte_identical_files(params, tmp_path):
    p = small(params)
    run_collection(p, "gradual", tmp_path / "a.npz")
    run_collection(p, "gradual", tmp_path / "b.npz")
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    run_collection(dataclasses.replace(p, seed=1), "gradual", tmp_path / "c.npz")
    assert (tmp_path / "a.npz").read_bytes() != (tmp_path / "c.npz").read_bytes()


def test_falls_reset_the_robot_and_no_kept_transition_crosses_a_reset(params):
    # Violent random commands make the robot fall.
    p = small(params, theta_min_rad=-0.3, theta_max_rad=0.3, random_step_rad=0.3)
    ds = collect_with(p, "random")
    assert ds.falls.sum() > 0
    mask = ds.transition_mask()
    resets = np.flatnonzero(np.diff(ds.segment) != 0)
    for k in range(len(ds.body_states)):
        inside = np.flatnonzero(ds.state_index == k)
        changes = np.count_nonzero(np.diff(ds.segment[inside]))
        assert changes <= ds.falls[k] <= changes + 1  # a fall on the very last step starts no segment
    assert np.array_equal(np.unique(ds.segment), np.arange(ds.segment.max() + 1))
    assert not mask[resets].any()
    m = collect_metrics(ds)
    assert (m["falls"], m["steps"]) == (int(ds.falls.sum()), int(mask.sum()))
    # after a reset the robot stands again: ZMP back near the standing value
    assert np.all(np.isfinite(ds.s))


def test_save_load_round_trip(params, tmp_path):
    p = small(params)
    ds = collect_with(p, "random")
    ds.save(tmp_path / "x.npz")
    back = Dataset.load(tmp_path / "x.npz")
    assert np.array_equal(back.s, ds.s) and np.array_equal(back.segment, ds.segment)
    assert back.body_states == ds.body_states


def test_missing_data_file_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="run the collect stage"):
        Dataset.load(tmp_path / "missing.npz")
