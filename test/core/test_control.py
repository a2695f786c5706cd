"""Control laws of eqs. (1.1)/(1.2), the wheel limit and the twist conversions."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from pulltoy_ros.core.control import (
    angle_to_twist, limit_wheels, pulltoy, require_finite, thruster, twist_to_wheels,
    wheels_to_twist)
from pulltoy_ros.core.errors import ConfigError
import pytest

SQRT2 = math.sqrt(2.0)
angles = st.floats(-math.pi, math.pi, allow_nan=False)
# Subnormal speeds (below 1e-308) underflow to 0 when scaled: not a wheel speed.
speeds = st.floats(-5.0, 5.0, allow_nan=False, allow_subnormal=False)

# phi_f -> (v_right, v_left) for A * V_c = 1, worked out by hand from eq. (1.2).
PULLTOY_BY_HAND = [
    (0.0, (1.0, 1.0)),                        # straight ahead: both wheels full
    (math.pi / 4, (1.0, 0.0)),                # cos = sin: the left wheel stops
    (math.pi / 2, (1.0, -1.0)),               # second branch: turn on the spot
    (3 * math.pi / 4, (SQRT2, -1.0)),         # V_r = -(cos - sin) = sqrt 2
    (math.pi, (1.0, -1.0)),                   # behind: turn left on the spot
    (-math.pi, (1.0, -1.0)),                  # -pi wraps to +pi, keeps its sign
    (-math.pi / 4, (0.0, 1.0)),               # negative: right and left transposed
    (-math.pi / 2, (-1.0, 1.0)),
    (-3 * math.pi / 4, (-1.0, SQRT2)),
    (2 * math.pi, (1.0, 1.0)),                # wrapped to 0
]


@pytest.mark.parametrize('phi, expected', PULLTOY_BY_HAND)
def test_pulltoy_matches_hand_computed_values_at_branch_edges(phi, expected):
    v_right, v_left = pulltoy(phi, 1.0, 1.0)
    assert (float(v_right), float(v_left)) == pytest.approx(expected, abs=1e-12)


def test_pulltoy_scales_with_gain_times_speed():
    v_right, v_left = pulltoy(3 * math.pi / 4, 0.5, 3.0)
    assert (float(v_right), float(v_left)) == pytest.approx((1.5 * SQRT2, -1.5))


def test_pulltoy_takes_arrays_and_broadcasts():
    phi = np.array([entry[0] for entry in PULLTOY_BY_HAND])
    v_right, v_left = pulltoy(phi, 1.0, 1.0)
    expected = np.array([entry[1] for entry in PULLTOY_BY_HAND])
    np.testing.assert_allclose(np.stack([v_right, v_left], axis=1), expected, atol=1e-12)


# Just inside +-pi: +-pi itself is one angle (both spin left), and wrap_angle may round an
# angle within an ulp of -pi up to +pi, so the mirror holds only away from it.
open_angles = st.floats(-math.pi + 1e-9, math.pi - 1e-9)


@given(open_angles)
def test_pulltoy_mirror_swaps_wheels(phi):
    right, left = pulltoy(phi, 1.0, 1.0)
    mirror_right, mirror_left = pulltoy(-phi, 1.0, 1.0)
    assert float(mirror_right) == pytest.approx(float(left), abs=1e-12)
    assert float(mirror_left) == pytest.approx(float(right), abs=1e-12)


@given(st.floats(0.0, 1e-3), st.sampled_from([math.pi / 2, -math.pi / 2]))
def test_pulltoy_is_continuous_at_half_pi(epsilon, edge):
    inside = np.array(pulltoy(edge - math.copysign(epsilon, edge), 1.0, 1.0))
    outside = np.array(pulltoy(edge + math.copysign(epsilon, edge), 1.0, 1.0))
    np.testing.assert_allclose(inside, outside, atol=3 * epsilon + 1e-12)


@given(open_angles)
def test_pulltoy_turns_towards_the_target(phi):
    v_right, v_left = pulltoy(phi, 1.0, 1.0)
    turn = float(v_right - v_left)
    if phi > 1e-9:
        assert turn > 0
    elif phi < -1e-9:
        assert turn < 0


def test_thruster_matches_eq_1_1():
    v_right, v_left = thruster(0.5, 1.0, 2.0, 0.075)
    assert (float(v_right), float(v_left)) == pytest.approx((1.075, 0.925))


@given(angles, st.floats(0.0, 50.0))
def test_thruster_mirror_swaps_wheels(omega, gain):
    right, left = thruster(omega, 1.0, gain, 0.075)
    mirror_right, mirror_left = thruster(-omega, 1.0, gain, 0.075)
    assert float(mirror_right) == pytest.approx(float(left))
    assert float(mirror_left) == pytest.approx(float(right))


@given(speeds, speeds, st.floats(0.1, 3.0))
def test_limit_wheels_never_exceeds_max_and_keeps_ratio(v_right, v_left, max_speed):
    right, left = limit_wheels(v_right, v_left, max_speed)
    assert max(abs(float(right)), abs(float(left))) <= max_speed * (1 + 1e-12)
    # Same ratio: the cross product of the two wheel vectors vanishes, signs kept.
    assert float(right) * v_left == pytest.approx(float(left) * v_right, abs=1e-9)
    assert np.sign(right) == np.sign(v_right) and np.sign(left) == np.sign(v_left)
    if max(abs(v_right), abs(v_left)) <= max_speed:
        assert (float(right), float(left)) == (v_right, v_left)


@given(speeds, speeds, st.floats(0.01, 0.5))
def test_twist_and_wheels_round_trip(v_right, v_left, separation):
    linear, angular = wheels_to_twist(v_right, v_left, separation)
    right, left = twist_to_wheels(linear, angular, separation)
    assert float(right) == pytest.approx(v_right, abs=1e-9)
    assert float(left) == pytest.approx(v_left, abs=1e-9)


def test_wheels_to_twist_matches_the_differential_drive_formula():
    linear, angular = wheels_to_twist(1.0, 0.5, 0.075)
    assert (float(linear), float(angular)) == pytest.approx((0.75, 0.5 / 0.075))


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize('call, name', [
    (lambda bad: pulltoy(bad, 1.0, 1.0), 'phi_f'),
    (lambda bad: pulltoy(0.0, bad, 1.0), 'v_c'),
    (lambda bad: pulltoy(0.0, 1.0, bad), 'gain'),
    (lambda bad: pulltoy(np.array([0.0, bad]), 1.0, 1.0), 'phi_f'),
    (lambda bad: thruster(bad, 1.0, 1.0, 0.075), 'omega'),
    (lambda bad: thruster(0.0, bad, 1.0, 0.075), 'v_c'),
    (lambda bad: thruster(0.0, 1.0, bad, 0.075), 'gain'),
    (lambda bad: thruster(0.0, 1.0, 1.0, bad), 'wheel_base'),
    (lambda bad: twist_to_wheels(bad, 0.0, 0.075), 'linear velocity'),
    (lambda bad: twist_to_wheels(0.0, bad, 0.075), 'angular velocity'),
])
def test_non_finite_input_raises_config_error_naming_the_argument(call, name, bad):
    with pytest.raises(ConfigError, match=f'^{name} must be finite'):
        call(bad)


def test_config_error_is_a_value_error():
    with pytest.raises(ValueError, match='speed must be finite'):
        require_finite('speed', [1.0, math.nan])


@settings(max_examples=50)
@given(st.lists(angles, min_size=1, max_size=20))
def test_pulltoy_never_asks_more_than_sqrt2_times_the_speed(phis):
    v_right, v_left = pulltoy(np.array(phis), 1.0, 1.0)
    assert np.max(np.abs(np.concatenate([v_right, v_left]))) <= SQRT2 + 1e-12


@settings(max_examples=300)
@given(st.floats(-2 * math.pi, 2 * math.pi), st.sampled_from(['pulltoy', 'thruster']),
       st.floats(0.0, 3.0), st.floats(0.0, 50.0), st.floats(0.02, 0.5), st.floats(0.1, 3.0))
def test_angle_to_twist_is_the_law_the_limit_and_the_twist_bit_for_bit(
        angle, method, speed, gain, separation, max_speed):
    """pulltoy_node's one compiled call equals the array functions chained."""
    if method == 'thruster':
        wheels = thruster(angle, speed, gain, separation)
    else:
        wheels = pulltoy(angle, speed, gain)
    expected = wheels_to_twist(*limit_wheels(*wheels, max_speed), separation)
    got = angle_to_twist(angle, method, speed, gain, separation, max_speed)
    assert got == (float(expected[0]), float(expected[1]))


@pytest.mark.parametrize('angle, reason', [
    (math.nan, 'must be finite'), (math.inf, 'beyond'), (-7.0, 'beyond'), (1e300, 'beyond')])
def test_angle_to_twist_refuses_what_is_no_angle(angle, reason):
    with pytest.raises(ConfigError, match=reason):
        angle_to_twist(angle, 'pulltoy', 1.0, 1.0, 0.075, 1.2)


def test_one_number_stays_a_float_and_is_checked():
    assert require_finite('speed', 2) == 2.0 and type(require_finite('speed', 2)) is float
    with pytest.raises(ConfigError, match='^speed must be finite, got inf'):
        require_finite('speed', math.inf)
    assert twist_to_wheels(1.0, 2.0, 0.1) == (1.1, 0.9)
