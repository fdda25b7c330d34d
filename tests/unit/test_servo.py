"""The servo's command ramp (dpmpbkit.robot.servo.CommandRamp)."""

import pytest

from dpmpbkit.robot.servo import CommandRamp


def test_at_5hz_the_ramp_gives_the_targets_of_the_ramp_within_one_period_float_for_float():
    """50 physics steps of ramp in chunks of 10 within a period of 100: the old per-period ramp's
    previous + (theta - previous) * j / chunks, then the command itself (E1-E9 byte-identical)."""
    ramp = CommandRamp(50, 10)
    previous = 0.0
    for command in (0.0123, -0.0071, -0.0071, 0.3, 1e-9):
        segments = ramp.segments(command, 100)
        if command == previous:
            assert segments == [(command, 100)]
        else:
            assert segments == [(previous + (command - previous) * j / 5, 10) for j in range(1, 6)] + [(command, 50)]
        previous = command


def test_a_held_command_is_reached_after_the_ramp_whatever_the_period():
    for period_steps in (5, 10, 33):
        ramp = CommandRamp(50, 10)
        reached, steps = None, 0
        while reached is None:
            for target, k in ramp.segments(0.01, period_steps):
                steps += k
                if target == 0.01 and reached is None:
                    reached = steps - k  # the target holds from the start of this segment
        assert reached == pytest.approx(50, abs=period_steps)


def test_a_new_command_restarts_the_ramp_from_the_servos_target():
    ramp = CommandRamp(50, 10)
    ramp.segments(0.01, 5)  # a tenth of the way: 0.001
    assert ramp.target == pytest.approx(0.001)
    (target, k), = ramp.segments(-0.01, 5)
    assert k == 5 and target == pytest.approx(0.001 + (-0.01 - 0.001) * 0.1)
