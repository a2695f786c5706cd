"""Action sets: offsets, phi_f of an action, the Pulltoy action of a state."""

from __future__ import annotations

import math

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.actions import ActionKind, ActionSet
from pulltoy_ros.core.discretize import Observation
from pulltoy_ros.core.errors import ConfigError
import pytest


def seen(ball_angle, goal_angle=0.0, ball_distance=1.0) -> Observation:
    """Observation of worlds with these bearings (rad) and ball distances (m)."""
    ball_angle = np.asarray(ball_angle, dtype=float)
    full = [np.broadcast_to(np.asarray(v, dtype=float), ball_angle.shape)
            for v in (ball_distance, goal_angle)]
    return Observation(np.zeros(ball_angle.shape, dtype=np.intp), ball_angle, full[0], full[1],
                       np.ones(ball_angle.shape))


def test_uneven_set_is_dense_around_the_ball_bearing():
    actions = ActionSet.make('uneven')
    np.testing.assert_allclose(np.degrees(actions.offsets),
                               [0, 10, -10, 30, -30, 75, -75, 180])
    assert actions.relative_to_ball


def test_even_and_fine_sets_are_evenly_spaced_around_the_heading():
    even = ActionSet.make('even')
    fine = ActionSet.make(ActionKind.FINE)
    assert even.size == ActionSet.make('uneven').size == 8
    assert fine.size == 32
    for actions in (even, fine):
        gaps = np.diff(np.unwrap(actions.offsets))
        np.testing.assert_allclose(gaps, 2 * math.pi / actions.size)
        assert not actions.relative_to_ball
        assert np.all(actions.offsets > -math.pi) and np.all(actions.offsets <= math.pi)


def test_uneven_angle_adds_the_offset_to_the_ball_bearing_and_wraps():
    actions = ActionSet.make('uneven')
    ball = np.array([0.2, 0.2, 3.0, -3.0])
    phi = actions.angles(np.array([0, 3, 5, 7]), seen(ball))
    expected = [0.2, 0.2 + math.radians(30), 3.0 + math.radians(75) - 2 * math.pi,
                -3.0 + math.pi]
    np.testing.assert_allclose(phi, expected)


def test_even_angle_ignores_the_ball():
    actions = ActionSet.make('even')
    phi = actions.angles(np.array([0, 2, 4, 6]), seen([1.0, -2.0, 0.5, 3.0]))
    np.testing.assert_allclose(phi, [0.0, math.pi / 2, math.pi, -math.pi / 2])


def test_pulltoy_action_is_offset_zero_for_uneven():
    actions = ActionSet.make('uneven')
    np.testing.assert_array_equal(actions.pulltoy_actions(np.array([0.0, 2.0, -3.1])), 0)


@pytest.mark.parametrize('bearing_deg, expected', [
    (0, 0), (22, 0), (23, 1), (-23, 7), (90, 2), (180, 4), (-179, 4), (-90, 6)])
def test_pulltoy_action_of_even_set_is_the_nearest_to_the_ball(bearing_deg, expected):
    actions = ActionSet.make('even')
    assert actions.pulltoy_actions(np.radians([bearing_deg]))[0] == expected


def test_fine_pulltoy_action_is_within_half_a_step_of_the_ball():
    actions = ActionSet.make('fine')
    bearing = np.linspace(-math.pi + 1e-6, math.pi, 1001)
    chosen = actions.angles(actions.pulltoy_actions(bearing), seen(bearing))
    error = np.angle(np.exp(1j * (chosen - bearing)))
    assert np.abs(error).max() <= math.pi / actions.size + 1e-9


def test_switching_uneven_set_follows_the_goal_once_the_ball_is_caught():
    actions = ActionSet.make('uneven', switch=0.04)
    obs = seen([0.5, 0.5, -1.0], goal_angle=[2.0, 2.0, 3.0], ball_distance=[0.2, 0.03, 0.039])
    phi = actions.angles(np.array([0, 0, 3]), obs)
    np.testing.assert_allclose(phi, [0.5, 2.0, 3.0 + math.radians(30) - 2 * math.pi])
    assert actions.table[0, 3] == 0.04


@pytest.mark.parametrize('kind, switch', [('uneven', 0.0), ('uneven', 0.04), ('even', 0.0),
                                          ('fine', 0.0)])
def test_nearest_action_reproduces_its_own_angle(kind, switch):
    actions = ActionSet.make(kind, switch)
    rng = np.random.default_rng(3)
    obs = seen(rng.uniform(-3, 3, 50), rng.uniform(-3, 3, 50), rng.uniform(0, 0.08, 50))
    chosen = rng.integers(0, actions.size, 50)
    np.testing.assert_array_equal(actions.nearest(actions.angles(chosen, obs), obs), chosen)


def test_unknown_action_set_lists_the_choices():
    with pytest.raises(ConfigError, match='uneven, even, fine'):
        ActionSet.make('coarse')


@pytest.mark.parametrize('actions', [ActionSet.make('uneven'), ActionSet.make('uneven', 0.04),
                                     ActionSet.make('even'), ActionSet.make('fine')],
                         ids=['uneven', 'uneven_switch', 'even', 'fine'])
def test_one_worlds_angle_kernel_is_its_angles_entry_bit_for_bit(actions):
    rng = np.random.default_rng(3)
    ball, goal = rng.uniform(-math.pi, math.pi, (2, 300))
    distance = rng.uniform(0.0, 0.1, 300)  # on both sides of the 0.04 m switch
    chosen = rng.integers(0, actions.size, 300)
    expected = actions.angles(chosen, seen(ball, goal, distance))
    for w in range(300):  # what the step-by-step agent publishes (kernels.agent_period)
        got = kernels.action_angle(actions.table, chosen[w], ball[w], distance[w], goal[w])
        assert got == expected[w]
