"""E10 (ours): the study rescaled to other control rates keeps its seconds."""

import numpy as np
import pytest
import yaml

from conftest import PARAMS, ROOT
from dpmpbkit.config import rate_online, rate_setting
from dpmpbkit.control import make_policy
from dpmpbkit.names import rate_model_run, rate_name
from dpmpbkit.stages.e10_control_rate import MEASURE_PERIOD_S, integral_zmp_error


def settings():
    p = PARAMS
    return [rate_setting(i, p.robot, p.collect, p.train, p.push, p.control_rate) for i in range(len(p.control_rate.periods_s))]


def test_every_rate_keeps_the_base_rates_seconds():
    base, *others = settings()
    assert base.collect == PARAMS.collect and base.push.steps == PARAMS.push.steps and base.factor == 1.0
    for i, s in enumerate(others, start=1):
        assert s.robot.control_period_s == s.period_s < base.period_s
        assert (s.train is None) == (s.long_horizon_steps is None) == (not PARAMS.control_rate.own_model(i))
        seconds = lambda n, t: n * t  # noqa: E731
        assert seconds(s.collect.steps_per_state, s.period_s) == pytest.approx(60.0, rel=0.01)
        assert seconds(s.collect.n_cnt, s.period_s) == pytest.approx(seconds(PARAMS.collect.n_cnt, base.period_s), rel=0.01)
        if s.train is not None:
            assert seconds(s.train.sequence_length, s.period_s) == pytest.approx(4.0, rel=0.02)
        assert seconds(s.push.steps, s.period_s) == pytest.approx(6.0, rel=0.01)
        assert seconds(s.push.standing_steps, s.period_s) == pytest.approx(1.0, rel=0.02)
        assert (s.collect.theta_min_rad, s.collect.theta_max_rad) == (PARAMS.collect.theta_min_rad, PARAMS.collect.theta_max_rad)
        assert s.push.max_push_delay_s == PARAMS.push.max_push_delay_s  # the push's phase range, in seconds


def test_online_adaptation_keeps_its_seconds_at_every_rate():
    base = PARAMS.online
    periods = PARAMS.control_rate.periods_s
    assert rate_online(0, base, PARAMS.control_rate) == base
    for i, period in enumerate(periods[1:], start=1):
        if not PARAMS.control_rate.own_model(i):  # no model of its own: nothing to adapt
            with pytest.raises(ValueError, match="no model of its own"):
                rate_online(i, base, PARAMS.control_rate)
            continue
        o = rate_online(i, base, PARAMS.control_rate)
        k = periods[0] / period
        for n, n0 in ((o.n_thre, base.n_thre), (o.online_steps, base.online_steps)):
            assert n * period == pytest.approx(n0 * periods[0], rel=0.02)  # the same seconds of robot time
        assert o.n_max == o.n_batch == PARAMS.control_rate.online_buffer_steps[i]  # N_batch = N_max, as the paper
        assert o.n_max * period <= base.n_max * periods[0] * 1.02  # the buffer: at most the base rate's seconds
        assert o.learning_rate * k == pytest.approx(base.learning_rate)  # k updates per base step: p moves as far per second


def test_the_collection_command_spreads_as_fast_per_second_at_every_rate():
    """The Proposed policy's theta_ref after 20 s has the same spread at 5 Hz and at 100 Hz."""
    spread = {}
    for s in (settings()[0], settings()[-1]):
        ends = []
        for seed in range(300):
            policy = make_policy("proposed", s.collect, seed)
            for _ in range(int(round(20.0 / s.period_s))):
                theta = policy.next()
            ends.append(theta)
        spread[s.period_s] = np.std(ends)
    slow, fast = spread.values()
    assert fast == pytest.approx(slow, rel=0.15)
    # and without the rescaling the 100 Hz walk would spread sqrt(20) times as fast: the test can fail
    assert abs(fast - slow) < 0.3 * (np.sqrt(20) - 1) * slow


def test_integral_error_counts_time_and_a_fall_as_the_bound():
    stand, after = 1.0, 2.0
    n_stand, n_after = int(stand / MEASURE_PERIOD_S), int(after / MEASURE_PERIOD_S)
    steady = [0.01] * n_stand + [0.03] * n_after  # 2 cm off for 2 s: 0.04 m s
    fell = [0.01] * n_stand + [0.03] * (n_after // 2)  # fell half way: the rest counts the bound
    ez = integral_zmp_error([steady, fell], stand, after)
    assert ez[0] == pytest.approx(0.04)
    from dpmpbkit.analysis.metrics import ZMP_BOUND_M
    assert ez[1] == pytest.approx(0.02 + ZMP_BOUND_M * after / 2)


def test_rate_names_and_the_dvc_stages_agree():
    periods = PARAMS.control_rate.periods_s
    assert rate_name(0.066) == "15hz" and rate_name(0.01) == "100hz" and rate_model_run(0.02) == "rate_50hz"
    stage = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["rate_model"]
    own = [i for i in range(1, len(periods)) if PARAMS.control_rate.own_model(i)]
    candidates = range(PARAMS.control_rate.model_candidates)
    assert rate_model_run(0.066, 0) == "rate_15hz" and rate_model_run(0.066, 2) == "rate_15hz_candidate2"
    assert stage["foreach"] == {rate_model_run(periods[i], k).removeprefix("rate_"): {"index": i, "candidate": k}
                                for i in own for k in candidates}
    deps = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["control_rate"]["deps"]
    models = {d for d in deps if d.startswith("data/models/rate_")}
    assert models == {f"data/models/{rate_model_run(periods[i], k)}.pt" for i in own for k in candidates}
