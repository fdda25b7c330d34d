"""MyoLeg (E11) as a plant: it stands on its ankle muscles, obeys theta_ref, takes pushes,
and refuses what it cannot be."""

import dataclasses

import numpy as np
import pytest
from conftest import PARAMS
from dpmpbkit.robot import BodyState, myoleg_kind
from dpmpbkit.robot.myoleg import MyoLeg
from dpmpbkit.robot.myoleg_model import compiled

KIND = myoleg_kind(PARAMS.myoleg)
FLOOR = PARAMS.myoleg.floor


def test_it_stands_at_the_grid_corners_and_its_state_is_z_f_l():
    for lean, offset in ((-5.0, -1.0), (5.0, 1.0)):
        robot = KIND(BodyState(lean, offset, 0.0, FLOOR), 0)
        s = [robot.reset()]
        for _ in range(50):  # 10 s
            s.append(robot.step(0.0))
            assert not robot.fallen, (lean, offset)
        s = np.array(s)
        assert s.shape[1] == len(KIND.state_labels) == 26
        z = s[:, 0]
        assert -0.03 < z.min() and z.max() < 0.15  # inside the support, -3.9 to +16.3 cm from the ankle
        assert 1e-4 < z[10:].std() < 0.01  # it sways a little (excitation noise), not more
        assert (s[:, 2:14] > -5.0).all()  # tensions pull (sensor noise 0.5 N)


def test_a_forward_command_moves_the_centre_of_pressure_forward():
    robot = KIND(BodyState(0.0, 0.0, 0.0, FLOOR), 1)
    standing = np.mean([robot.reset()[0]] + [robot.step(0.0)[0] for _ in range(4)])
    after = [robot.step(0.01)[0] for _ in range(10)]
    assert np.mean(after[3:]) > standing + 0.004  # about 1.6 cm/deg after the dip the wrong way


def test_same_seed_same_states_other_seed_other_noise():
    def run(seed):
        robot = KIND(BodyState(0.0, 0.0, 0.0, FLOOR), seed)
        return np.array([robot.reset()] + [robot.step(0.005) for _ in range(3)])

    assert np.array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_a_push_acts_forward_and_a_large_one_falls():
    def pushed(force):
        robot = KIND(BodyState(0.0, 0.0, 0.0, FLOOR), 0)
        z0 = robot.reset()[0]
        robot.schedule_push(force, 0.2, link="torso")
        z = [robot.step(0.0)[0] for _ in range(10)]
        return z0, z, robot.fallen

    z0, z, fell = pushed(30.0)
    assert not fell and max(z) > z0 + 0.02  # forward: the centre of pressure goes to the toes
    assert pushed(150.0)[2]


def test_body_changes_and_bad_input_are_refused_by_name():
    with pytest.raises(ValueError, match="torso lean 20"):
        MyoLeg(PARAMS.myoleg, BodyState(20.0, 0.0, 0.0, FLOOR), 0)
    with pytest.raises(ValueError, match="no arms"):
        MyoLeg(PARAMS.myoleg, BodyState(0.0, 0.0, -60.0, FLOOR), 0)
    with pytest.raises(ValueError, match="one floor"):
        MyoLeg(PARAMS.myoleg, BodyState(0.0, 0.0, 0.0, "Hard-Bare"), 0)
    with pytest.raises(ValueError, match="no muscle soleos_l"):
        misspelt = {k: tuple("soleos" if m == "soleus" else m for m in getattr(PARAMS.myoleg, k))
                    for k in ("ankle_muscles", "state_muscles", "plantarflexors")}
        compiled(dataclasses.replace(PARAMS.myoleg, **misspelt), 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="myoleg.model 'myolegz'"):
        compiled(dataclasses.replace(PARAMS.myoleg, model="myolegz"), 0.0, 0.0, 0.0)
    robot = MyoLeg(PARAMS.myoleg, BodyState(0.0, 0.0, 0.0, FLOOR), 0, plantarflexor_scale=0.5)
    soleus = robot.model.actuator("soleus_l").id
    assert robot.model.actuator_gainprm[soleus, 2] == pytest.approx(0.5 * compiled(
        PARAMS.myoleg, 0.0, 0.0, 0.0).actuator_gainprm[soleus, 2])
    with pytest.raises(ValueError, match="no link"):
        robot.schedule_push(10.0, 0.2, link="chest")
