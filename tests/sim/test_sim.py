import dataclasses
import math

import numpy as np
import pytest

from conftest import push_with
from dpmpbkit.robot.contact import contact_cop
from dpmpbkit.robot import LENGTH, N_STATE, TENSION, ZMP, BodyState, Humanoid, mjcf as robot_model, sim_body_states

FOOT_HALF_LENGTH = max(abs(x) for x in robot_model.PAD_X)


def all_body_states(params):
    states = sim_body_states(params.collect)
    e8 = params.shoe_experiment
    for shoe in params.shoes:
        for spine, elbow in e8.postures.values():
            state = BodyState(spine, 0.0, elbow, shoe)
            if state not in states:
                states.append(state)
    return states


def test_sixteen_shoe_posture_states_and_nine_sim_states(params):
    # Hard-Bare/M, /Z and /P are sim states (-5, 0), (0, 0) and (5, 0) too.
    assert len(all_body_states(params)) == 9 + 16 - 3


@pytest.mark.parametrize("index", range(22))
def test_every_body_state_stands_60s_without_balance_control(params, index):
    body = all_body_states(params)[index]
    robot = Humanoid(params.robot, params.shoes, body, seed=index)
    robot.reset()
    for _ in range(int(60 / params.robot.control_period_s)):
        robot.step(0.0)
        assert not robot.fallen, body.name
    assert np.all(np.abs(robot.zmp_true()) < [FOOT_HALF_LENGTH, 0.2])


def test_chest_push_at_neutral_state_does_not_topple(params):
    robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
    robot.reset()
    z0 = robot.zmp_true()[0]
    robot.schedule_push(params.push.force_n, params.push.duration_s)
    peak = 0.0
    for _ in range(params.push.steps):
        robot.step(0.0)
        peak = max(peak, abs(robot.zmp_true()[0] - z0))
        assert not robot.fallen
    assert peak > 0.01  # the push is felt: the ZMP moves by more than a centimetre


def test_load_cell_zmp_matches_contact_centre_of_pressure(params):
    robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
    robot.reset()
    worst = np.abs(robot.zmp_true() - contact_cop(robot)).max()
    robot.schedule_push(params.push.force_n, params.push.duration_s)
    for _ in range(40):  # every 10 physics steps over the push and after it
        robot.advance(10)
        worst = max(worst, np.abs(robot.zmp_true() - contact_cop(robot)).max())
    assert worst < 1e-3
    # the load cells carry the whole weight
    weight = robot.model.body_subtreemass[robot._pelvis_id] * 9.81
    assert robot.load_cell_forces().sum() == pytest.approx(weight, rel=0.02)


def test_state_shape_and_units(params):
    robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
    s = robot.reset()
    assert s.shape == (N_STATE,) == (26,)
    assert np.all(np.abs(s[ZMP]) < 0.2)  # metres
    assert np.all((s[TENSION] > 50) & (s[TENSION] < 150))  # newtons, near the 100 N target
    assert np.all((s[LENGTH] > 0.2) & (s[LENGTH] < 0.4))  # metres


def test_tensions_never_negative(params):
    robot = Humanoid(params.robot, params.shoes, BodyState(5.0, -5.0, 0.0, params.collect.shoe), seed=0)
    robot.reset()
    rng = np.random.default_rng(1)
    for _ in range(20):
        robot.theta_ref = float(rng.uniform(-0.02, 0.02))
        robot._set_controls(robot.theta_ref)
        for _ in range(robot.physics_steps_per_control):
            robot.advance(1)
            assert np.all(robot.muscle_tension() >= 0)


def test_theta_ref_moves_the_real_ankle_the_right_way(params):
    pitches = {}
    for command in (-0.02, 0.0, 0.02):
        robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
        robot.reset()
        for _ in range(10):
            robot.step(command)
        pitches[command] = robot.ankle_pitch()
        assert not robot.fallen
    assert pitches[-0.02] < pitches[0.0] < pitches[0.02]
    assert pitches[0.02] - pitches[0.0] == pytest.approx(0.02, rel=0.3)


@pytest.mark.parametrize("offset_deg", [-5.0, 5.0])
def test_calibration_offset_shifts_the_standing_ankle_by_about_the_offset(params, offset_deg):
    def standing_pitch(offset):
        robot = Humanoid(params.robot, params.shoes, BodyState(0.0, offset, 0.0, params.collect.shoe), seed=0)
        robot.reset()
        return math.degrees(robot.ankle_pitch())

    shift = standing_pitch(offset_deg) - standing_pitch(0.0)
    assert shift == pytest.approx(offset_deg, abs=1.0)


def test_push_acts_for_exactly_round_duration_over_dt_steps_on_the_chest_only(params):
    robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
    robot.reset()
    dt = params.robot.timestep_s
    expected = round(params.push.duration_s / dt)
    assert robot.schedule_push(30.0, params.push.duration_s, delay_s=0.05) == expected
    chest = robot.model.body("chest").id
    for _ in range(400):
        robot.advance(1)
        rows = np.flatnonzero(np.abs(robot.data.xfrc_applied).sum(axis=1))
        # xfrc_applied holds the force of the physics step that was just taken (or is cleared)
        if rows.size:
            assert rows.tolist() == [chest]
            assert robot.data.xfrc_applied[chest, :3] == pytest.approx([30.0, 0.0, 0.0])
            assert not robot.data.xfrc_applied[chest, 3:].any()
    assert robot.push_steps_applied == expected == 100
    assert not robot.data.xfrc_applied.any()


def test_push_split_across_control_steps_still_lasts_exactly(params):
    robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
    robot.reset()
    robot.schedule_push(30.0, 0.2, delay_s=0.13)  # starts inside one control period, ends in the next
    robot.step(0.0)
    assert 0 < robot.push_steps_applied < 100
    robot.step(0.0)
    assert robot.push_steps_applied == 100
    assert not robot.data.xfrc_applied.any()


def test_same_seed_same_observations_different_seed_different_noise(params):
    def run(seed):
        robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=seed)
        out = [robot.reset()]
        for u in (0.01, -0.01, 0.0):
            out.append(robot.step(u))
        return np.array(out)

    a, b, c = run(3), run(3), run(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_a_robot_stood_up_from_the_kept_settle_moves_bit_for_bit_as_one_that_settled(params):
    """reset() copies the settled robot of a body state it has settled before (per process):
    the copy must hold everything the physics carries on from, and the key everything a
    settle depends on."""
    from dpmpbkit.robot import kept

    def run(robot_params, push):
        robot = Humanoid(robot_params, params.shoes, BodyState(2.5, -1.0, 0.0, params.collect.shoe), seed=5)
        out = [robot.reset()]
        if push:
            robot.schedule_push(30.0, 0.2, (1.0, 0.0, 0.0), 0.05, "chest")
        for u in (0.01, -0.02, 0.0, 0.005):
            out.append(robot.step(u))
        return np.array(out)

    kept.forget()
    settled, again = run(params.robot, push=True), run(params.robot, push=True)
    assert np.array_equal(settled, again)
    softer = dataclasses.replace(params.robot, target_tension_n=60.0)  # not in the MJCF: the controls while settling
    kept.forget()
    alone = run(softer, push=False)
    kept.forget()
    run(params.robot, push=False)
    assert np.array_equal(run(softer, push=False), alone)


def test_unknown_shoe_is_a_clear_error(params):
    with pytest.raises(KeyError, match="Bare-Feet"):
        Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, "Bare-Feet"), seed=0)


def test_shoes_differ_hard_pair_and_soft_pair_alike(params):
    """Sole sink under the body's weight: hard soles sink little and alike, soft ones more."""
    sink = {}
    for shoe in params.shoes:
        robot = Humanoid(params.robot, params.shoes, BodyState(0.0, 0.0, 0.0, shoe), seed=0)
        robot.reset()
        sink[shoe] = robot_model.PAD_RADIUS - robot.data.geom_xpos[robot._pad_geoms, 2].mean()
    hard = abs(sink["Hard-Bare"] - sink["Hard-White"])
    soft = abs(sink["Soft-Pink"] - sink["Soft-Navy"])
    across = min(abs(sink[h] - sink[s]) for h in ("Hard-Bare", "Hard-White") for s in ("Soft-Pink", "Soft-Navy"))
    assert hard < across and soft < across
    assert sink["Soft-Pink"] > 2 * sink["Hard-Bare"]


def test_shoes_differ_in_the_zmp_response_to_the_same_push(params):
    """The same 30 N push, no control: E_z differs for all four shoes; the peak of z_x puts
    the hard pair and the soft pair each closer within than across."""
    import dataclasses

    from dpmpbkit.analysis.metrics import zmp_error
    from dpmpbkit.control import HoldController

    p = dataclasses.replace(params, push=dataclasses.replace(params.push, standing_steps=2))
    ez, peak = {}, {}
    for shoe in ("Hard-Bare", "Hard-White", "Soft-Pink", "Soft-Navy"):
        rec = push_with(p, BodyState(0.0, 0.0, 0.0, shoe), HoldController, 30.0, trials=1, steps=15, seed=0)
        ez[shoe] = float(zmp_error(rec.s, rec.z_offset, rec.fall_step)[0])
        peak[shoe] = float(np.max(rec.s[0, :, 0] - rec.z_offset[0, 0]))
    assert len({round(v, 5) for v in ez.values()}) == 4
    within = max(abs(peak["Hard-Bare"] - peak["Hard-White"]), abs(peak["Soft-Pink"] - peak["Soft-Navy"]))
    across = min(abs(peak[h] - peak[s]) for h in ("Hard-Bare", "Hard-White") for s in ("Soft-Pink", "Soft-Navy"))
    assert within < across


def test_the_servo_ramps_over_command_ramp_s_at_every_control_rate(params):
    """A held command is reached along a ramp of command_ramp_s whatever the control period; a new
    command restarts the ramp from where the servo's target is (not from the last command)."""
    ramp_s = params.robot.command_ramp_s
    for period in (0.2, 0.02, 0.01):
        robot = Humanoid(dataclasses.replace(params.robot, control_period_s=period, settle_s=0.5), params.shoes,
                         BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
        robot.reset()
        targets = []
        for _ in range(int(round(0.3 / period))):
            robot.step(0.01)
            targets.append(robot.servo.target)
        reached = next(i for i, t in enumerate(targets) if t == 0.01)
        assert (reached + 1) * period == pytest.approx(max(ramp_s, period))
        if period < ramp_s:
            assert targets[0] == pytest.approx(0.01 * period / ramp_s)  # linear: one period's share
    robot = Humanoid(dataclasses.replace(params.robot, control_period_s=0.01, settle_s=0.5), params.shoes,
                     BodyState(0.0, 0.0, 0.0, params.collect.shoe), seed=0)
    robot.reset()
    for _ in range(3):
        robot.step(0.01)
    halfway = robot.servo.target
    robot.step(-0.01)  # from 0.003 toward -0.01 over 0.1 s: a tenth of the way in the first 10 ms
    assert robot.servo.target == pytest.approx(halfway + (-0.01 - halfway) * 0.1)
