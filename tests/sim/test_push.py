"""Push tests: seeded trials, raw records, and metrics equal to a plain recomputation."""

import dataclasses

import numpy as np
import pytest

from conftest import push_with, standing
from dpmpbkit.analysis.metrics import ZMP_BOUND_M, push_metrics
from dpmpbkit.control import HoldController
from dpmpbkit.loops import PushRecord
from dpmpbkit.robot import TENSION


@pytest.fixture(scope="module")
def fast(params):
    return dataclasses.replace(params, robot=dataclasses.replace(params.robot, settle_s=0.5),
                               push=dataclasses.replace(params.push, standing_steps=2))


@pytest.fixture(scope="module")
def record(fast):
    return push_with(fast, standing(), HoldController, 30.0, trials=3, steps=8, seed=5)


def test_record_shapes_and_seeded_trials(record, fast):
    assert record.s.shape == (3, 9, 26) and record.u.shape == (3, 8) and record.z_offset.shape == (3, 2)
    assert len(set(np.round(record.push_delay_s, 6))) == 3  # trials differ in push phase
    assert np.all((0 <= record.push_delay_s) & (record.push_delay_s < fast.push.max_push_delay_s))
    again = push_with(fast, standing(), HoldController, 30.0, trials=3, steps=8, seed=5)
    assert np.array_equal(record.s, again.s)


def test_metrics_equal_a_plain_recomputation_from_the_saved_file(record, tmp_path):
    record.save(tmp_path / "r.npz")
    raw = np.load(tmp_path / "r.npz")
    s, off = raw["s"], raw["z_offset"]
    e_z = [sum(abs(s[i, t, 0] - off[i, 0]) for t in range(1, s.shape[1])) for i in range(s.shape[0])]
    steps = [np.linalg.norm(s[i, t, 2:14] - s[i, t - 1, 2:14]) for i in range(s.shape[0]) for t in range(1, s.shape[1])]
    m = push_metrics(PushRecord.load(tmp_path / "r.npz"), TENSION)
    assert m["E_z"] == pytest.approx(np.mean(e_z), rel=1e-12)
    assert m["E_z_std"] == pytest.approx(np.std(e_z, ddof=1), rel=1e-12)  # the sample standard deviation
    assert m["E_f"] == pytest.approx(np.sqrt(np.mean(np.square(steps))), rel=1e-12)
    assert m["falls"] == 0


def test_a_fall_is_marked_and_counted_at_the_zmp_bound(fast):
    rec = push_with(fast, standing(), HoldController, 150.0, trials=1, steps=15, seed=0)
    assert rec.falls == 1
    f = rec.fall_step[0]
    assert np.isnan(rec.s[0, f + 1:]).all() and np.isfinite(rec.s[0, : f + 1]).all()
    m = push_metrics(rec, TENSION)
    before = np.abs(rec.s[0, 1 : f + 1, 0] - rec.z_offset[0, 0]).sum()
    assert m["E_z"] == pytest.approx(before + ZMP_BOUND_M * (15 - f))


def test_the_candidate_with_fewer_falls_then_lower_error_on_the_tuning_trials_is_chosen(fast):
    from dpmpbkit.control import PDController
    from dpmpbkit.loops import choose_candidate
    from dpmpbkit.robot import humanoid_kind

    push = dataclasses.replace(fast.push, pd_tuning_trials=2, steps=8)
    plant = humanoid_kind(fast.robot, fast.shoes)
    period = fast.robot.control_period_s
    tuned = lambda: PDController(-0.03, 0.003, period)  # noqa: E731 (E5's tuned gains: it stands)
    falls = lambda: PDController(3.0, 0.0, period)  # noqa: E731 (the wrong sign, far too strong: it falls)
    choice = choose_candidate(plant, push, standing(), [falls, HoldController, tuned], seed=7)
    assert len(choice["tuning_E_z"]) == len(choice["tuning_falls"]) == 3
    assert choice["tuning_falls"][0] >= 1 and choice["tuning_falls"][1:] == [0, 0]
    best = 1 + int(np.argmin(choice["tuning_E_z"][1:]))  # fewest falls first, then the lowest E_z
    assert choice["chosen"] == best and choice["tuning_E_z"][2] < choice["tuning_E_z"][1]
