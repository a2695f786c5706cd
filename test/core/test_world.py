"""
Physics invariants of the batch World: walls, ball, goals, determinism, batching.

The default robot is ``vss`` (grip-limited wheels, rolling ball, a robot with mass);
tests of the instant-wheel, kicked-ball numbers run on ``ideal`` explicitly. The vss
physics itself (wheel limits, spin, rolling, bounces, pushing, energy) is tested in
test_physics.py.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from pulltoy_ros.core.control import pulltoy
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.robots import robot_config
from pulltoy_ros.core.world import (
    BALL_VX, BALL_VY, BALL_X, BALL_Y, Placement, ROBOT_X, ROBOT_Y, ROBOT_YAW, Scenario,
    STATE_SIZE, V_LEFT, V_RIGHT, World, WorldConfig)
import pytest

CONFIG = WorldConfig()
IDEAL = robot_config('ideal')


def random_commands(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Wheel commands up to twice the limit, so that the limit rule is exercised too."""
    return tuple(rng.uniform(-2.0, 2.0, (2, n)) * CONFIG.max_wheel_speed)


def still_world(placement: Placement, config: WorldConfig = CONFIG) -> World:
    world = World(config)
    world.reset(np.random.default_rng(0), Scenario.GIVEN, placement=placement)
    return world


def assert_robot_inside(world: World, step: int) -> None:
    s = world.state
    c = world.config
    half = c.robot_half_size
    # The square's corners, from its centre, heading and half side.
    for corner_x, corner_y in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        x = s[ROBOT_X] + half * (corner_x * np.cos(s[ROBOT_YAW]) - corner_y * np.sin(s[ROBOT_YAW]))
        y = s[ROBOT_Y] + half * (corner_x * np.sin(s[ROBOT_YAW]) + corner_y * np.cos(s[ROBOT_YAW]))
        assert np.all(np.abs(x) <= c.half_length + 1e-9), f'step {step}: corner beyond x wall'
        assert np.all(np.abs(y) <= c.half_width + 1e-9), f'step {step}: corner beyond y wall'


def assert_ball_inside(world: World, step: int) -> None:
    s = world.state
    c = world.config
    loose = world.scored == 0
    assert np.all(np.abs(s[BALL_Y]) <= c.half_width - c.ball_radius + 1e-9), f'step {step}'
    assert np.all(np.abs(s[BALL_X, loose]) <= c.half_length + 1e-9), f'step {step}'
    assert np.all(np.abs(s[BALL_X, ~loose]) == c.half_length + c.ball_radius), f'step {step}'


@pytest.mark.parametrize('scenario', [Scenario.RANDOM, Scenario.MOVING_BALL, Scenario.DEFENSE])
def test_robot_and_ball_stay_inside_the_field_under_random_commands(scenario):
    rng = np.random.default_rng(7)
    world = World(n=256)
    world.reset(rng, scenario)
    for step in range(400):
        world.step(*random_commands(rng, world.n))
        assert_robot_inside(world, step)
        assert_ball_inside(world, step)
        assert np.all(np.abs(world.state[[V_RIGHT, V_LEFT]]) <= CONFIG.max_wheel_speed)
        assert np.all(np.isfinite(world.state)), f'step {step}'


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_robot_stays_inside_the_field_for_any_seed(seed):
    rng = np.random.default_rng(seed)
    world = World(n=8)
    world.reset(rng, Scenario.RANDOM)
    for step in range(120):
        world.step(*random_commands(rng, world.n))
        assert_robot_inside(world, step)
        assert_ball_inside(world, step)


@pytest.mark.parametrize('config', [CONFIG, IDEAL], ids=['vss', 'ideal'])
def test_step_commands_are_scaled_to_the_max_wheel_speed_keeping_the_ratio(config):
    world = still_world(Placement(0.0, 0.0, 0.0, 0.5, 0.5), config)
    top = config.max_wheel_speed
    for _ in range(10):  # the vss wheels reach their targets within 0.25 s
        world.step(np.array([2 * top]), np.array([top]))
    assert world.state[V_RIGHT, 0] == pytest.approx(top)
    assert world.state[V_LEFT, 0] == pytest.approx(top / 2)


def test_ideal_ball_bounces_off_a_side_wall_losing_speed_by_the_restitution():
    world = still_world(Placement(-0.5, -0.5, 0.0, 0.0, 0.5, 0.0, 0.5), IDEAL)
    for step in range(80):  # 2 s: reaches the wall at y = 0.65 and comes back
        before = world.state[BALL_VY, 0]
        world.step(np.zeros(1), np.zeros(1))
        assert_ball_inside(world, step)
        after = world.state[BALL_VY, 0]
        if after < 0:
            break
    else:
        pytest.fail('the ball never came back from the wall')
    friction = IDEAL.ball_deceleration * IDEAL.control_period
    assert -after == pytest.approx(IDEAL.wall_restitution * before, abs=friction)
    assert world.state[BALL_VX, 0] == 0.0


def test_ball_bounces_off_a_short_wall_outside_the_goal_mouth():
    world = still_world(Placement(0.0, -0.5, 0.0, 0.6, 0.5, 0.6, 0.0))
    for _ in range(40):
        world.step(np.zeros(1), np.zeros(1))
        assert_ball_inside(world, 0)
    assert world.state[BALL_VX, 0] < 0
    assert world.scored[0] == 0


@pytest.mark.parametrize('direction, expected', [(1.0, 1), (-1.0, -1)])
def test_ball_rolling_into_a_goal_mouth_is_scored_and_stays(direction, expected):
    world = still_world(Placement(0.0, 0.5, 0.0, 0.5 * direction, 0.05, 0.8 * direction, 0.0))
    for _ in range(80):
        world.step(np.zeros(1), np.zeros(1))
    assert world.scored[0] == expected
    assert world.state[BALL_X, 0] == direction * (CONFIG.half_length + CONFIG.ball_radius)
    assert world.state[BALL_VX, 0] == 0.0 and world.state[BALL_VY, 0] == 0.0


@pytest.mark.parametrize('side', [1.0, -1.0])
def test_ball_sliding_along_the_goal_line_bounces_off_the_post_without_jumping(side):
    world = still_world(Placement(0.0, -0.5, 0.0, 0.0, 0.0))
    # In the mouth, its centre short of the line (the pocket), rolling towards a post.
    world.state[[BALL_X, BALL_Y, BALL_VX, BALL_VY], 0] = (
        CONFIG.half_length - 0.6 * CONFIG.ball_radius, 0.1 * side, 0.0, 0.5 * side)
    pocket_x = CONFIG.half_length - CONFIG.ball_radius
    previous_x = world.state[BALL_X, 0]
    for _ in range(20):
        world.step(np.zeros(1), np.zeros(1))
        x, y = world.state[BALL_X, 0], world.state[BALL_Y, 0]
        assert not (x > pocket_x and abs(y) >= CONFIG.goal_width / 2), 'past the post'
        assert abs(x - previous_x) < 0.5 * CONFIG.control_period + 1e-9, 'the ball jumped'
        previous_x = x
    # Off the post's round end: back out of the mouth, into the field.
    assert world.state[BALL_VX, 0] < 0 and world.state[BALL_X, 0] < pocket_x
    assert world.scored[0] == 0


def test_reset_clears_the_score():
    world = still_world(Placement(0.0, 0.5, 0.0, 0.6, 0.0, 1.0, 0.0))
    for _ in range(20):
        world.step(np.zeros(1), np.zeros(1))
    assert world.scored[0] == 1
    world.reset(np.random.default_rng(1))
    assert world.scored[0] == 0


@pytest.mark.parametrize('config', [CONFIG, IDEAL], ids=['vss', 'ideal'])
def test_friction_stops_a_rolling_ball_after_v_squared_over_two_a(config):
    speed = 0.4
    world = still_world(Placement(0.0, 0.5, 0.0, -0.6, -0.3, speed, 0.0), config)
    for _ in range(int(speed / config.ball_deceleration / config.control_period) + 10):
        world.step(np.zeros(1), np.zeros(1))
    assert world.state[BALL_VX, 0] == 0.0
    travelled = world.state[BALL_X, 0] + 0.6
    step = config.control_period / config.substeps
    expected = speed**2 / (2 * config.ball_deceleration)
    assert travelled == pytest.approx(expected, abs=speed * step)


def test_ideal_robot_driving_straight_kicks_the_ball_ahead():
    world = still_world(Placement(-0.3, 0.0, 0.0, -0.2, 0.0), IDEAL)
    for _ in range(20):
        world.step(np.ones(1), np.ones(1))
        gap = world.state[BALL_X, 0] - world.state[ROBOT_X, 0]
        assert gap >= IDEAL.robot_half_size + IDEAL.ball_radius - 1e-9, 'ball inside robot'
    assert world.state[BALL_X, 0] > -0.2 + 0.3
    assert world.state[BALL_VX, 0] > 1.0, 'a robot at 1 m/s should knock the ball faster'
    assert world.state[BALL_Y, 0] == pytest.approx(0.0, abs=1e-12)


def ball_penetration(world: World) -> np.ndarray:
    """How deep each ball reaches into its robot's square (m; <= 0 when apart)."""
    s = world.state
    half = world.config.robot_half_size
    dx, dy = s[BALL_X] - s[ROBOT_X], s[BALL_Y] - s[ROBOT_Y]
    cos_yaw, sin_yaw = np.cos(s[ROBOT_YAW]), np.sin(s[ROBOT_YAW])
    lx, ly = cos_yaw * dx + sin_yaw * dy, cos_yaw * dy - sin_yaw * dx
    gap = np.hypot(lx - np.clip(lx, -half, half), ly - np.clip(ly, -half, half))
    inside = (np.abs(lx) < half) & (np.abs(ly) < half)
    return np.where(inside, world.config.ball_radius + half, world.config.ball_radius - gap)


@pytest.mark.parametrize('config', [CONFIG, IDEAL], ids=['vss', 'ideal'])
def test_ball_squeezed_against_a_wall_holds_the_robot_back(config):
    world = still_world(Placement(0.0, -0.55, -math.pi / 2, 0.0, -0.61), config)
    for step in range(40):
        world.step(np.ones(1), np.ones(1))
        assert_ball_inside(world, step)
        assert_robot_inside(world, step)
        assert ball_penetration(world)[0] < 1e-9, f'step {step}: ball inside the robot'
    assert world.state[ROBOT_Y, 0] > -0.65 + 2 * config.ball_radius + config.robot_half_size - 1e-9


@pytest.mark.parametrize('scenario', [Scenario.MOVING_BALL, Scenario.DEFENSE])
def test_ball_pressed_by_pulltoy_never_ends_a_step_inside_the_robot(scenario):
    rng = np.random.default_rng(1)
    world = World(n=512)
    world.reset(rng, scenario)
    deep = 0
    for step in range(300):
        phi_f = world.bearing_from_front(world.state[BALL_X], world.state[BALL_Y])
        world.step(*pulltoy(phi_f, 1.2, 1.0))
        depth = ball_penetration(world)
        assert depth.max() < CONFIG.ball_radius, f'step {step}: ball centre inside a robot'
        deep += np.sum(depth > 1e-3)
        world.reset(rng, scenario, mask=world.scored != 0)
    # Left: a ball jammed in a corner or against a goal post with the robot at the wall.
    assert deep <= 1e-4 * world.n * 300, f'{deep} world-steps with a ball > 1 mm deep'


def test_ideal_robot_moves_at_the_commanded_twist():
    world = still_world(Placement(0.0, 0.0, 0.0, 0.5, 0.5), IDEAL)
    world.step(np.full(1, 0.8), np.full(1, 0.8))
    assert world.state[ROBOT_X, 0] == pytest.approx(0.8 * IDEAL.control_period)
    world = still_world(Placement(0.0, 0.0, 0.0, 0.5, 0.5), IDEAL)
    world.step(np.full(1, 0.3), np.full(1, -0.3))
    turn = 0.6 / IDEAL.wheel_separation * IDEAL.control_period
    assert world.state[ROBOT_YAW, 0] == pytest.approx(turn)
    assert world.state[ROBOT_X, 0] == pytest.approx(0.0, abs=1e-12)


def test_acceleration_limit_slews_the_wheels():
    config = WorldConfig(max_wheel_accel=4.0)
    world = still_world(Placement(0.0, 0.0, 0.0, 0.5, 0.5), config)
    world.step(np.ones(1), -np.ones(1))
    slew = 4.0 * config.control_period
    assert world.state[[V_RIGHT, V_LEFT], 0] == pytest.approx([slew, -slew])


def run(world: World, seed: int, steps: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(steps):
        world.step(*random_commands(rng, world.n))
        states.append(world.state.copy())
    return states


@pytest.mark.parametrize('scenario', [Scenario.RANDOM, Scenario.MOVING_BALL, Scenario.DEFENSE])
def test_same_seed_gives_the_same_run(scenario):
    runs = []
    for _ in range(2):
        world = World(n=32)
        world.reset(np.random.default_rng(3), scenario)
        runs.append(run(world, 4, 200))
    for step, (first, second) in enumerate(zip(*runs)):
        assert np.array_equal(first, second), f'step {step}'


def test_different_seeds_give_different_starts():
    worlds = [World(n=4), World(n=4)]
    for seed, world in enumerate(worlds):
        world.reset(np.random.default_rng(seed))
    assert not np.array_equal(worlds[0].state, worlds[1].state)


def test_random_starts_keep_robot_and_ball_apart():
    world = World(n=4096)
    world.reset(np.random.default_rng(5), Scenario.MOVING_BALL)
    s = world.state
    gap = np.hypot(s[BALL_X] - s[ROBOT_X], s[BALL_Y] - s[ROBOT_Y])
    assert gap.min() >= 0.10
    assert_robot_inside(world, 0)
    assert_ball_inside(world, 0)


def test_each_scenario_starts_the_ball_as_its_docstring_says():
    c = CONFIG
    rng = np.random.default_rng(8)
    world = World(n=4096)
    world.reset(rng, Scenario.RANDOM)
    assert not world.state[[BALL_VX, BALL_VY]].any()
    world.reset(rng, Scenario.MOVING_BALL)
    speed = np.hypot(world.state[BALL_VX], world.state[BALL_VY])
    assert speed.min() >= 0.2 - 1e-12 and speed.max() <= 0.6 + 1e-12
    world.reset(rng, Scenario.DEFENSE)
    s = world.state
    speed = np.hypot(s[BALL_VX], s[BALL_VY])
    assert speed.min() >= 0.4 - 1e-12 and speed.max() <= 0.7 + 1e-12
    assert s[BALL_X].min() >= 0.0 and np.all(s[BALL_VX] < 0)
    # Rolling straight on, the ball crosses the own goal line inside the mouth.
    crossing_y = s[BALL_Y] + s[BALL_VY] * (-c.half_length - s[BALL_X]) / s[BALL_VX]
    assert np.abs(crossing_y).max() <= 0.75 * (c.goal_width / 2 - c.ball_radius) + 1e-9


@pytest.mark.parametrize('law', ['random', 'pulltoy'])
# Still balls start moving one by one as robots push them; robots ramp, turn and push.
@pytest.mark.parametrize('scenario', [Scenario.MOVING_BALL, Scenario.RANDOM])
@pytest.mark.parametrize('robot', ['vss', 'ideal'])
def test_batch_of_n_equals_n_single_world_runs_bit_for_bit(law, scenario, robot):
    n, steps = 16, 200
    config = robot_config(robot)
    rng = np.random.default_rng(11)
    batch = World(config, n=n)
    batch.reset(rng, scenario)
    singles = []
    for column in range(n):
        single = World(config)
        single.state[:] = batch.state[:, column:column + 1]
        singles.append(single)
    commands = np.random.default_rng(12).uniform(-2, 2, (steps, 2, n))
    for step in range(steps):
        if law == 'pulltoy':
            commands[step] = pulltoy(
                batch.bearing_from_front(batch.state[BALL_X], batch.state[BALL_Y]), 1.2, 1.0)
        batch.step(commands[step, 0], commands[step, 1])
        for column, single in enumerate(singles):
            if law == 'pulltoy':
                v_right, v_left = pulltoy(single.bearing_from_front(
                    single.state[BALL_X], single.state[BALL_Y]), 1.2, 1.0)
                assert v_right[0] == commands[step, 0, column], f'step {step} world {column}'
            single.step(commands[step, 0, column:column + 1],
                        commands[step, 1, column:column + 1])
            assert np.array_equal(single.state[:, 0], batch.state[:, column]), (
                f'step {step} world {column}')
            assert single.scored[0] == batch.scored[column]


def test_reset_with_mask_only_touches_the_masked_worlds():
    world = World(n=6)
    world.reset(np.random.default_rng(0))
    before = world.state.copy()
    mask = np.array([True, False, True, False, False, False])
    world.reset(np.random.default_rng(1), mask=mask)
    assert np.array_equal(world.state[:, ~mask], before[:, ~mask])
    assert not np.array_equal(world.state[:, mask], before[:, mask])


def test_given_placement_is_copied_into_every_world_and_yaw_wrapped():
    world = World(n=3)
    world.reset(np.random.default_rng(0), Scenario.GIVEN,
                placement=Placement(0.1, 0.2, 3 * math.pi, 0.3, 0.4, 0.5, 0.6))
    expected = [0.1, 0.2, math.pi, 0.0, 0.0, 0.3, 0.4, 0.5, 0.6]
    assert world.state.shape == (STATE_SIZE, 3)
    np.testing.assert_allclose(world.state, np.array(expected)[:, None] * np.ones(3))


def test_ball_distance_is_measured_from_the_front_edge_centre():
    world = still_world(Placement(0.0, 0.0, math.pi / 2, 0.0, 0.1))
    assert world.ball_distance()[0] == pytest.approx(0.1 - CONFIG.robot_half_size)
    assert not world.caught()[0]
    world = still_world(Placement(0.0, 0.0, math.pi / 2, 0.0, 0.07))
    assert world.caught()[0]


def test_bearings_are_counter_clockwise_from_the_heading():
    world = still_world(Placement(0.0, 0.0, math.pi / 2, -0.3, 0.0))
    assert world.bearing_from_centre(-0.3, 0.0)[0] == pytest.approx(math.pi / 2)
    assert world.bearing_from_front(0.0, 0.5)[0] == pytest.approx(0.0)


@pytest.mark.parametrize('placement, match', [
    (Placement(0.74, 0.0, 0.0, 0.0, 0.0), 'robot start'),
    (Placement(0.0, -0.64, 0.0, 0.0, 0.0), 'robot start'),
    (Placement(0.0, 0.0, 0.0, 0.74, 0.0), 'ball start'),
    (Placement(0.0, 0.0, 0.0, 0.0, 0.64), 'ball start'),
    (Placement(0.0, 0.0, math.nan, 0.0, 0.0), 'placement must be finite'),
])
def test_placement_outside_the_field_is_refused(placement, match):
    with pytest.raises(ConfigError, match=match):
        still_world(placement)


def test_given_scenario_needs_a_placement():
    with pytest.raises(ConfigError, match='needs a placement'):
        World().reset(np.random.default_rng(0), Scenario.GIVEN)


@pytest.mark.parametrize('bad', [math.nan, math.inf])
def test_non_finite_command_raises_and_leaves_the_state_alone(bad):
    world = still_world(Placement(0.0, 0.0, 0.0, 0.3, 0.3))
    before = world.state.copy()
    with pytest.raises(ConfigError, match='v_left command must be finite'):
        world.step(np.zeros(1), np.array([bad]))
    assert np.array_equal(world.state, before)


@pytest.mark.parametrize('changes, match', [
    ({'field_length': 0.0}, 'field_length must be > 0'),
    ({'robot_size': -0.1}, 'robot_size must be finite and >= 0'),
    ({'max_wheel_speed': math.nan}, 'max_wheel_speed must be finite'),
    ({'ball_radius': math.inf}, 'ball_radius must be finite'),
    ({'control_period': '0.025'}, 'control_period must be a number'),
    ({'catch_distance': True}, 'catch_distance must be a number'),
    ({'substeps': 1.5}, 'substeps must be an integer'),
    ({'substeps': 0}, 'substeps must be an integer'),
    ({'goal_width': 1.5}, 'goal_width 1.5 must be smaller'),
    ({'wall_restitution': 1.5}, 'restitutions must be in'),
    ({'max_wheel_accel': 0.0}, 'max_wheel_accel must be > 0'),
    ({'ball_mass': math.inf}, 'ball_mass must be finite'),
    ({'robot_friction': -0.5}, 'robot_friction must be finite and >= 0'),
    ({'wall_tangential_restitution': 1.2}, 'restitutions must be in'),
    ({'robot': ''}, 'robot must be a profile name'),
    ({'robot': 3}, 'robot must be a profile name'),
])
def test_world_config_refuses_bad_values(changes, match):
    with pytest.raises(ConfigError, match=match):
        WorldConfig(**changes)


def test_world_needs_at_least_one_world():
    with pytest.raises(ConfigError, match='number of worlds must be >= 1, got 0'):
        World(n=0)


def test_scenario_parse_names_the_choices():
    assert Scenario.parse('defense') is Scenario.DEFENSE
    with pytest.raises(ConfigError, match="unknown scenario 'attack'; choose one of random"):
        Scenario.parse('attack')


def test_a_new_config_takes_effect_at_the_next_step():
    world = still_world(Placement(0.0, 0.0, 0.0, 0.5, 0.5))
    world.config = IDEAL  # the sim node's robot parameter, changed at run time
    world.step(np.ones(1), np.ones(1))
    assert world.state[V_RIGHT, 0] == 1.0  # instant wheels, not the vss ramp
