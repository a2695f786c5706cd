"""The paper's 11,520-state discretization: digits, edges, reachability."""

from __future__ import annotations

import math

import numpy as np

from pulltoy_ros.core.discretize import (
    ANGLE_BINS, angle_bins, bin_centres, check_edges, distance_bins, StateSpace,
    VELOCITY_CLASSES)
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.world import (
    BALL_VX, BALL_VY, BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, STATE_SIZE, WorldConfig)
import pytest

SPACE = StateSpace()
HALF = WorldConfig().robot_half_size
GOAL_X, GOAL_Y = WorldConfig().opponent_goal


def make_state(ball_angle, ball_distance, goal_angle, goal_distance, velocity=(0.0, 0.0)):
    """
    (9, N) states with the given features seen from the front edge centre.

    ``velocity`` is (along, across) the front->ball line, in m/s.
    """
    values = (ball_angle, ball_distance, goal_angle, goal_distance, *velocity)
    ball_angle, ball_distance, goal_angle, goal_distance, along, across = (
        np.ravel(v) for v in np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in values)))
    n = ball_angle.size
    # Front point on a circle around the goal, heading chosen so the goal is at goal_angle.
    front_x = GOAL_X - goal_distance
    front_y = np.full(n, GOAL_Y)
    yaw = -goal_angle
    state = np.zeros((STATE_SIZE, n))
    state[ROBOT_YAW] = yaw
    state[ROBOT_X] = front_x - HALF * np.cos(yaw)
    state[ROBOT_Y] = front_y - HALF * np.sin(yaw)
    direction = yaw + ball_angle
    state[BALL_X] = front_x + ball_distance * np.cos(direction)
    state[BALL_Y] = front_y + ball_distance * np.sin(direction)
    state[BALL_VX] = along * np.cos(direction) - across * np.sin(direction)
    state[BALL_VY] = along * np.sin(direction) + across * np.cos(direction)
    return state


def test_default_space_has_the_papers_11520_states():
    assert SPACE.shape == (12, 4, 12, 4, 5)
    assert SPACE.size == 11520


def test_every_state_index_is_reached_by_its_digits():
    digits = np.stack(np.unravel_index(np.arange(SPACE.size), SPACE.shape))
    ball_d = np.array([0.05, 0.2, 0.45, 0.8])
    goal_d = np.array([0.2, 0.45, 0.8, 1.2])
    speed = 0.3
    velocity = np.array([(0, 0), (speed, 0), (0, speed), (-speed, 0), (0, -speed)])
    state = make_state(bin_centres(digits[0]), ball_d[digits[1]], bin_centres(digits[2]),
                       goal_d[digits[3]], velocity[digits[4]].T)
    index = SPACE.observe(state).index
    np.testing.assert_array_equal(index, np.arange(SPACE.size))


def test_observe_gives_the_features_it_was_built_from():
    state = make_state(0.5, 0.25, -1.0, 0.7)
    obs = SPACE.observe(state)
    assert obs.ball_angle[0] == pytest.approx(0.5)
    assert obs.ball_distance[0] == pytest.approx(0.25)
    assert obs.goal_angle[0] == pytest.approx(-1.0)
    assert obs.goal_distance[0] == pytest.approx(0.7)


def test_angle_bin_0_is_centred_ahead_and_bins_count_counter_clockwise():
    deg = math.radians
    angles = np.array([0.0, deg(14.9), deg(15.0), deg(-15.0), deg(-15.1), deg(44.9),
                       deg(-44.9), math.pi, -math.pi + 1e-9, deg(165.1), deg(-165.1)])
    np.testing.assert_array_equal(angle_bins(angles), [0, 0, 1, 0, 11, 1, 11, 6, 6, 6, 6])


def test_bin_centres_invert_the_bins():
    centres = bin_centres(np.arange(ANGLE_BINS))
    np.testing.assert_array_equal(angle_bins(centres), np.arange(ANGLE_BINS))
    assert centres[6] == pytest.approx(math.pi)


def test_a_distance_on_an_edge_falls_in_the_upper_bin():
    edges = SPACE.ball_edges
    distances = np.array([0.0, edges[0] - 1e-9, edges[0], edges[1], edges[2], 5.0])
    np.testing.assert_array_equal(distance_bins(distances, edges), [0, 0, 1, 2, 3, 3])
    state = make_state(0.0, np.array(edges) + 1e-9, 0.0, 0.5)
    np.testing.assert_array_equal(SPACE.decode(SPACE.observe(state).index)[1], [1, 2, 3])


def test_velocity_classes_of_a_few_moving_balls_in_a_batch_are_those_of_each_alone():
    rng = np.random.default_rng(3)
    n = 40
    velocity = np.zeros((2, n))
    velocity[:, [4, 17]] = rng.uniform(-0.5, 0.5, (2, 2))  # fewer than a quarter move
    state = make_state(rng.uniform(-3, 3, n), rng.uniform(0.05, 0.9, n),
                       rng.uniform(-3, 3, n), rng.uniform(0.1, 1.2, n), velocity)
    batch = SPACE.observe(state).index
    alone = [SPACE.observe(state[:, [k]]).index[0] for k in range(n)]
    np.testing.assert_array_equal(batch, alone)
    assert (SPACE.decode(batch)[4][[4, 17]] > 0).all()


def test_velocity_classes_still_away_left_towards_right():
    s = SPACE.still_speed
    velocity = np.array([(0.9 * s, 0.0), (0.3, 0.1), (0.1, 0.3), (-0.3, -0.1), (0.1, -0.3)])
    state = make_state(0.3, 0.4, 0.0, 0.5, velocity.T)
    classes = SPACE.decode(SPACE.observe(state).index)[4]
    np.testing.assert_array_equal(classes, np.arange(VELOCITY_CLASSES))


@pytest.mark.parametrize('edges, match', [
    ((), 'at least one edge'),
    ((0.3, 0.1), 'strictly increasing'),
    ((0.1, 0.1), 'strictly increasing'),
    ((0.1, math.inf), 'finite'),
    ((math.nan,), 'finite'),
    ((-0.1, 0.2), '> 0'),
])
def test_bad_edges_are_refused(edges, match):
    with pytest.raises(ConfigError, match=match):
        check_edges('ball_edges', edges)
    with pytest.raises(ConfigError, match='ball_edges'):
        StateSpace(ball_edges=edges)


def test_edge_counts_set_the_number_of_distance_bins():
    space = StateSpace(ball_edges=(0.2,), goal_edges=(0.2, 0.4, 0.6, 0.8))
    assert space.shape == (12, 2, 12, 5, 5)


def test_still_speed_must_be_positive():
    with pytest.raises(ConfigError, match='still_speed'):
        StateSpace(still_speed=0.0)
