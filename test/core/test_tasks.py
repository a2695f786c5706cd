"""Rewards eq. (1.4)-(1.6) at their thresholds, episode ends and task names."""

from __future__ import annotations

import math

import numpy as np

from pulltoy_ros.core.discretize import StateSpace
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.tasks import Rewards, Task
from pulltoy_ros.core.world import (
    BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, Scenario, STATE_SIZE, WorldConfig)
import pytest

CONFIG = WorldConfig()
SPACE = StateSpace(CONFIG)
HALF = CONFIG.robot_half_size
CATCH = CONFIG.catch_distance
REACH = 0.2


def state(robot_x, robot_y, yaw, ball_x, ball_y):
    s = np.zeros((STATE_SIZE, 1))
    s[[ROBOT_X, ROBOT_Y, ROBOT_YAW, BALL_X, BALL_Y], 0] = robot_x, robot_y, yaw, ball_x, ball_y
    return s


def ball_ahead(front_x, front_y, yaw, distance):
    """Build a state whose ball is ``distance`` straight ahead of the front edge centre."""
    robot_x, robot_y = front_x - HALF * math.cos(yaw), front_y - HALF * math.sin(yaw)
    return state(robot_x, robot_y, yaw, front_x + distance * math.cos(yaw),
                 front_y + distance * math.sin(yaw))


def outcome(task, s, caught_before=None):
    caught_before = np.zeros(1, dtype=bool) if caught_before is None else caught_before
    reward, terminated, success = Rewards(task, CONFIG, REACH)(SPACE.observe(s), s,
                                                               caught_before)
    return float(reward[0]), bool(terminated[0]), bool(success[0])


@pytest.mark.parametrize('distance, expected', [
    (CATCH - 1e-6, (1.0, True, True)), (CATCH + 1e-6, (0.0, False, False))])
def test_ball_reward_is_1_and_terminal_below_the_catch_distance(distance, expected):
    assert outcome(Task.BALL, ball_ahead(0.0, 0.0, 0.3, distance)) == expected


def test_ball_to_goal_pays_the_first_catch_once_and_does_not_end():
    s = ball_ahead(-0.3, 0.0, 0.0, CATCH / 2)
    memory = np.zeros(1, dtype=bool)
    assert outcome(Task.BALL_TO_GOAL, s, memory) == (1.0, False, False)
    assert memory[0]
    assert outcome(Task.BALL_TO_GOAL, s, memory) == (0.0, False, False)


@pytest.mark.parametrize('goal_distance, expected', [
    (REACH - 1e-3, (2.0, True, True)), (REACH + 1e-3, (1.0, False, False))])
def test_ball_to_goal_pays_2_and_ends_when_caught_near_the_goal(goal_distance, expected):
    goal_x, _ = CONFIG.opponent_goal
    s = ball_ahead(goal_x - goal_distance, 0.0, 0.0, CATCH / 2)
    assert outcome(Task.BALL_TO_GOAL, s) == expected


def test_being_near_the_goal_without_the_ball_pays_nothing():
    goal_x, _ = CONFIG.opponent_goal
    s = ball_ahead(goal_x - 0.1, 0.0, math.pi, 0.3)
    for task in (Task.BALL_TO_GOAL, Task.OFFENSE, Task.DEFENSE):
        assert outcome(task, s) == (0.0, False, False)


@pytest.mark.parametrize('task', [Task.BALL_TO_GOAL, Task.OFFENSE, Task.DEFENSE])
def test_goals_end_the_episode_scored_pays_2_own_goal_fails(task):
    half = CONFIG.half_length
    scored = state(0.0, 0.0, 0.0, half + 0.01, 0.05)
    own_goal = state(0.0, 0.0, 0.0, -half - 0.01, -0.05)
    wide = state(0.0, 0.0, 0.0, half + 0.01, CONFIG.goal_width / 2 + 0.01)
    assert outcome(task, scored) == (2.0, True, True)
    assert outcome(task, own_goal) == (0.0, True, False)
    assert outcome(task, wide) == (0.0, False, False)


@pytest.mark.parametrize('heading_off_deg, expected', [
    (29.0, (1.0, True, True)), (31.0, (0.0, True, False)), (-29.0, (1.0, True, True))])
def test_offense_pays_1_only_facing_within_30_deg_of_the_goal(heading_off_deg, expected):
    goal_x, goal_y = CONFIG.opponent_goal
    front_x, front_y = -0.4, 0.2
    to_goal = math.atan2(goal_y - front_y, goal_x - front_x)
    s = ball_ahead(front_x, front_y, to_goal + math.radians(heading_off_deg), CATCH / 2)
    assert outcome(Task.OFFENSE, s) == expected


def test_offense_pays_2_when_caught_near_the_goal():
    goal_x, _ = CONFIG.opponent_goal
    s = ball_ahead(goal_x - 0.1, 0.0, math.pi / 2, CATCH / 2)
    assert outcome(Task.OFFENSE, s) == (2.0, True, True)


@pytest.mark.parametrize('angle_deg, expected', [
    (28.0, (1.0, True, True)), (32.0, (0.0, True, False)), (-28.0, (1.0, True, True)),
    (150.0, (0.0, True, False))])
def test_defense_pays_1_when_the_robot_is_within_30_deg_of_the_ball_goal_line(
        angle_deg, expected):
    ball_x, ball_y = 0.1, 0.1
    own_x, own_y = CONFIG.own_goal
    to_goal = math.atan2(own_y - ball_y, own_x - ball_x)
    # Robot centre on a ray from the ball at angle_deg from the ball->own goal line,
    # facing the ball, its front edge touching it.
    direction = to_goal + math.radians(angle_deg)
    centre_distance = HALF + CATCH / 2
    robot_x = ball_x + centre_distance * math.cos(direction)
    robot_y = ball_y + centre_distance * math.sin(direction)
    s = state(robot_x, robot_y, direction + math.pi, ball_x, ball_y)
    assert outcome(Task.DEFENSE, s) == expected


def test_task_names_scenarios_and_time_limits():
    assert Task.parse('ball_to_goal') is Task.BALL_TO_GOAL
    assert Task.DEFENSE.scenario is Scenario.DEFENSE
    assert Task.BALL.scenario is Scenario.RANDOM
    assert all(task.time_limit > 0 for task in Task)
    with pytest.raises(ConfigError, match='ball, ball_to_goal, offense, defense'):
        Task.parse('goalie')


def test_goal_reach_must_be_positive():
    with pytest.raises(ConfigError, match='goal_reach'):
        Rewards(Task.BALL_TO_GOAL, CONFIG, goal_reach=-1.0)
