"""
The fast kernels agree with the plain reference of core/equations.py.

Every comparison goes through the public API (``World.step``, ``StateSpace.observe``,
``Rewards``, ``control.pulltoy``, ``qlearning.td_update``) and starts both sides from the
same state: contacts make long runs diverge chaotically, so the world step is compared one
control period at a time, and only contact-free runs as trajectories. The tolerance is
1e-9 (absolute and relative): the two differ by rounding only (the kernel's rotation-carried
heading and Taylor half-turn, sqrt against hypot, the order of products), which the
comparisons show to stay below 1e-12. A perturbed constant in the reference breaks the
agreement, so it is not true by construction.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from pulltoy_ros.core import equations
from pulltoy_ros.core.control import pulltoy, thruster
from pulltoy_ros.core.discretize import StateSpace
from pulltoy_ros.core.qlearning import td_update
from pulltoy_ros.core.robots import ROBOTS
from pulltoy_ros.core.tasks import Rewards, Task
from pulltoy_ros.core.world import (
    BALL_VX, BALL_VY, BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, STATE_SIZE, V_LEFT, V_RIGHT,
    World, WorldConfig)
import pytest

TOLERANCE = 1e-9
VSS = ROBOTS['vss']
IDEAL = ROBOTS['ideal']


def random_states(c: WorldConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """
    (9, n) states anywhere in the field, with the ball often where something happens.

    A quarter of the balls lie within 9 cm of the robot's centre (contacts), a quarter in
    a goal mouth next to its line (posts, scoring), a quarter within 3 cm of a long wall;
    wheels and ball velocities are random (up to about 2 m/s).
    """
    state = np.zeros((STATE_SIZE, n))
    robot_x_limit = c.half_length - c.robot_size
    robot_y_limit = c.half_width - c.robot_size
    ball_x_limit = c.half_length - c.ball_radius
    ball_y_limit = c.half_width - c.ball_radius
    state[ROBOT_X] = rng.uniform(-robot_x_limit, robot_x_limit, n)
    state[ROBOT_Y] = rng.uniform(-robot_y_limit, robot_y_limit, n)
    state[ROBOT_YAW] = rng.uniform(-math.pi, math.pi, n)
    state[[V_RIGHT, V_LEFT]] = rng.uniform(-c.max_wheel_speed, c.max_wheel_speed, (2, n))
    state[BALL_X] = rng.uniform(-ball_x_limit, ball_x_limit, n)
    state[BALL_Y] = rng.uniform(-ball_y_limit, ball_y_limit, n)
    kind = np.arange(n) % 4
    near = kind == 1
    direction = rng.uniform(-math.pi, math.pi, n)
    reach = rng.uniform(0.0, 0.09, n)
    state[BALL_X, near] = (state[ROBOT_X] + reach * np.cos(direction))[near]
    state[BALL_Y, near] = (state[ROBOT_Y] + reach * np.sin(direction))[near]
    mouth = kind == 2
    side = np.sign(direction)
    state[BALL_X, mouth] = (side * rng.uniform(ball_x_limit - 0.03, ball_x_limit, n))[mouth]
    state[BALL_Y, mouth] = rng.uniform(-c.goal_width / 2, c.goal_width / 2, n)[mouth]
    wall = kind == 3
    state[BALL_Y, wall] = (side * rng.uniform(ball_y_limit - 0.03, ball_y_limit, n))[wall]
    state[BALL_X] = np.clip(state[BALL_X], -ball_x_limit, ball_x_limit)
    state[BALL_Y] = np.clip(state[BALL_Y], -ball_y_limit, ball_y_limit)
    state[[BALL_VX, BALL_VY]] = rng.normal(0.0, 0.8, (2, n))
    return state


def random_commands(c: WorldConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """(2, n) wheel commands up to twice the top speed, so that half of them get scaled."""
    return rng.uniform(-2.0, 2.0, (2, n)) * c.max_wheel_speed


def kernel_step(c: WorldConfig, states: np.ndarray, commands: np.ndarray,
                scored: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    world = World(c, states.shape[1])
    world.state = states
    if scored is not None:
        world.scored[:] = scored
    world.step(commands[0], commands[1])
    return world.state.copy(), world.scored.astype(int)


def reference_step(c: WorldConfig, states: np.ndarray, commands: np.ndarray,
                   scored: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    n = states.shape[1]
    scored = np.zeros(n, dtype=int) if scored is None else scored
    results = [equations.step(c, tuple(states[:, w]), commands[0, w], commands[1, w],
                              int(scored[w])) for w in range(n)]
    return (np.array([state for state, _ in results]).T,
            np.array([score for _, score in results]))


def deviation(reference: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Per world, the largest difference relative to max(1, |value|); yaw as an angle."""
    difference = np.abs(reference - kernel) / np.maximum(1.0, np.abs(reference))
    difference[ROBOT_YAW] = np.abs(np.angle(np.exp(1j * (reference[ROBOT_YAW]
                                                         - kernel[ROBOT_YAW]))))
    return difference.max(axis=0)


def assert_agree(c: WorldConfig, states: np.ndarray, commands: np.ndarray,
                 scored: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Step both sides once from ``states``; return the reference's states and scores."""
    reference, reference_scored = reference_step(c, states, commands, scored)
    kernel, kernel_scored = kernel_step(c, states, commands, scored)
    worst = deviation(reference, kernel)
    w = int(np.argmax(worst))
    assert worst[w] <= TOLERANCE, (
        f'{c.robot}: world {w} from {states[:, w].tolist()} under {commands[:, w].tolist()}:'
        f'\nreference {reference[:, w].tolist()}\nkernel    {kernel[:, w].tolist()}')
    np.testing.assert_array_equal(reference_scored, kernel_scored)
    return reference, reference_scored


def column(robot=(0.0, 0.0, 0.0), wheels=(0.0, 0.0), ball=(0.5, 0.5, 0.0, 0.0)) -> np.ndarray:
    """One hand-placed (9, 1) state: robot (x, y, yaw), wheels (right, left), ball."""
    return np.array([[*robot, *wheels, *ball]], dtype=float).T


def one_step(c: WorldConfig, state: np.ndarray, command, scored: int = 0) -> tuple[np.ndarray,
                                                                                   int]:
    """Both sides agree on one period of a hand-placed state; the reference's result."""
    after, after_scored = assert_agree(c, state, np.array([command], dtype=float).T,
                                       np.array([scored]))
    return after[:, 0], int(after_scored[0])


# -- the world step from random states -----------------------------------------------------

@pytest.mark.parametrize('name', ROBOTS)
def test_one_period_from_random_states_agrees_for_every_robot(name):
    c = ROBOTS[name]
    rng = np.random.default_rng(17)
    states = random_states(c, rng, 800)
    assert_agree(c, states, random_commands(c, rng, 800))


@pytest.mark.parametrize('name', ROBOTS)
def test_contact_free_trajectories_agree_for_twenty_periods(name):
    c = ROBOTS[name]
    rng = np.random.default_rng(5)
    n = 40
    # Robot near the centre, ball still in a far corner: no contact within 20 periods.
    start = np.zeros((STATE_SIZE, n))
    start[ROBOT_X] = rng.uniform(-0.05, 0.05, n)
    start[ROBOT_Y] = rng.uniform(-0.05, 0.05, n)
    start[ROBOT_YAW] = rng.uniform(-math.pi, math.pi, n)
    start[BALL_X], start[BALL_Y] = c.half_length - 0.05, c.half_width - 0.05
    commands = random_commands(c, rng, n * 20).reshape(2, 20, n)
    world = World(c, n)
    world.state = start
    reference = start.copy()
    for period in range(20):
        world.step(commands[0, period], commands[1, period])
        reference, _ = reference_step(c, reference, commands[:, period])
        assert deviation(reference, world.state).max() <= TOLERANCE, period
    assert np.all(np.hypot(reference[ROBOT_X], reference[ROBOT_Y]) < 0.5)


# (field, new value) pairs the random states are sensitive to, per physics.
MUTATIONS = {
    'vss': [('ball_deceleration', 0.15), ('wall_restitution', 0.31),
            ('wall_tangential_restitution', 0.75), ('robot_friction', 0.51),
            ('robot_mass', 0.16), ('ball_inertia_ratio', 0.41), ('max_wheel_accel', 7.7),
            ('max_turn_rate', 29.0), ('bounce_min_speed', 0.3), ('wheel_separation', 0.078)],
    'ideal': [('robot_restitution', 0.31), ('wall_restitution', 0.61),
              ('ball_deceleration', 0.11), ('max_wheel_speed', 1.19)],
}


@pytest.mark.parametrize('name, field, value', [
    (name, field, value) for name, pairs in MUTATIONS.items() for field, value in pairs])
def test_a_reference_with_one_constant_changed_disagrees_with_the_kernel(name, field, value):
    c = ROBOTS[name]
    rng = np.random.default_rng(17)
    states = random_states(c, rng, 800)
    commands = random_commands(c, rng, 800)
    mutated = dataclasses.replace(c, **{field: value})
    reference, _ = reference_step(mutated, states, commands)
    kernel, _ = kernel_step(c, states, commands)
    assert deviation(reference, kernel).max() > 1e3 * TOLERANCE


# -- the world step from hand-placed states, one per branch --------------------------------

def test_ramped_wheels_gain_at_most_the_grip_limit_and_instant_wheels_take_the_command():
    c = VSS
    h = c.control_period / c.substeps
    ramped, _ = one_step(c, column(), (c.max_wheel_speed, c.max_wheel_speed))
    gain = c.max_wheel_accel * h
    assert ramped[V_RIGHT] == pytest.approx(c.substeps * gain, abs=1e-12)
    # Driven straight from rest: the k-th substep moves k * gain * h.
    assert ramped[ROBOT_X] == pytest.approx(gain * h * 15, abs=1e-12)
    instant, _ = one_step(IDEAL, column(), (1.0, 1.0))
    assert (instant[V_RIGHT], instant[V_LEFT]) == (1.0, 1.0)
    assert instant[ROBOT_X] == pytest.approx(IDEAL.control_period, abs=1e-12)


def test_commands_above_top_speed_are_scaled_keeping_their_ratio():
    after, _ = one_step(IDEAL, column(), (2.4, 1.2))
    assert after[V_RIGHT] == pytest.approx(1.2) and after[V_LEFT] == pytest.approx(0.6)


def test_a_spin_beyond_the_turn_limit_closes_on_the_mean_wheel_speed():
    c = VSS
    after, _ = one_step(c, column(wheels=(1.1, -1.1)), (c.max_wheel_speed, -c.max_wheel_speed))
    half_limit = c.max_turn_rate * c.wheel_separation / 2
    assert (after[V_RIGHT], after[V_LEFT]) == pytest.approx((half_limit, -half_limit))


def test_a_turning_robot_moves_along_the_chords_of_its_arc():
    c = IDEAL
    after, _ = one_step(c, column(), (0.6, 0.3))
    angular = 0.3 / c.wheel_separation
    turned = angular * c.control_period
    radius = 0.45 / angular
    # Each substep moves its arc's length along its chord: the period's chord of the arc,
    # lengthened by (a/2) / sin(a/2) for the substep's turn a.
    substep_turn = turned / c.substeps
    lengthening = (substep_turn / 2) / math.sin(substep_turn / 2)
    assert after[ROBOT_YAW] == pytest.approx(turned, abs=1e-12)
    assert after[ROBOT_X] == pytest.approx(radius * math.sin(turned) * lengthening, abs=1e-12)
    assert after[ROBOT_Y] == pytest.approx(radius * (1 - math.cos(turned)) * lengthening,
                                           abs=1e-12)


@pytest.mark.parametrize('yaw', [0.0, math.pi / 4])
@pytest.mark.parametrize('name', ROBOTS)
def test_the_wall_holds_a_robot_driving_into_it(name, yaw):
    c = ROBOTS[name]
    extent = c.robot_half_size * (math.cos(yaw) + math.sin(yaw))
    start = column(robot=(c.half_length - extent - 0.001, 0.0, yaw))
    after, _ = one_step(c, start, (1.0, 1.0))
    assert after[ROBOT_X] == pytest.approx(c.half_length - extent, abs=1e-12)


def test_a_free_ball_slows_by_its_deceleration_and_stops():
    c = VSS
    after, _ = one_step(c, column(ball=(0.0, 0.3, 0.3, 0.4)), (0.0, 0.0))
    speed = 0.5 - c.ball_deceleration * c.control_period
    assert (after[BALL_VX], after[BALL_VY]) == pytest.approx((0.6 * speed, 0.8 * speed))
    stopped, _ = one_step(c, column(ball=(0.0, 0.3, 0.001, 0.0)), (0.0, 0.0))
    assert (stopped[BALL_VX], stopped[BALL_VY]) == (0.0, 0.0)


VSS_PHYSICS = [name for name, c in ROBOTS.items() if not c.instant_wheels]


@pytest.mark.parametrize('name', VSS_PHYSICS)
def test_a_long_wall_reflects_the_ball_with_restitution(name):
    c = ROBOTS[name]
    slowing = c.ball_deceleration * c.control_period / c.substeps
    # Reaches the wall in the second substep: two substeps of friction before, three after.
    after, _ = one_step(c, column(ball=(0.0, 0.62, 0.0, 1.0)), (0.0, 0.0))
    assert after[BALL_VY] == pytest.approx(-(c.wall_restitution * (1 - 2 * slowing)
                                             - 3 * slowing), abs=1e-12)
    assert after[BALL_Y] < c.half_width - c.ball_radius


@pytest.mark.parametrize('name', ROBOTS)
def test_a_short_wall_beside_the_goal_reflects_the_ball(name):
    c = ROBOTS[name]
    after, scored = one_step(c, column(ball=(0.72, 0.4, 1.0, 0.5)), (0.0, 0.0))
    assert after[BALL_VX] < 0 and after[BALL_X] < c.half_length - c.ball_radius
    assert after[BALL_VY] == pytest.approx(0.5 * c.wall_tangential_restitution, rel=0.01)
    assert scored == 0


def test_a_ball_slower_than_the_bounce_minimum_stops_at_the_wall():
    after, _ = one_step(VSS, column(ball=(0.0, 0.6283, 0.0, 0.05)), (0.0, 0.0))
    assert after[BALL_VY] == 0.0


@pytest.mark.parametrize('name', ROBOTS)
def test_a_post_turns_a_ball_back_into_the_field(name):
    c = ROBOTS[name]
    after, scored = one_step(c, column(ball=(0.72, 0.19, 1.0, 0.0)), (0.0, 0.0))
    post_gap = math.hypot(after[BALL_X] - c.half_length, after[BALL_Y] - c.goal_width / 2)
    assert after[BALL_VY] < 0 and after[BALL_VX] < 1.0 and scored == 0
    assert post_gap >= c.ball_radius - 1e-12


@pytest.mark.parametrize('side', [1.0, -1.0])
@pytest.mark.parametrize('name', ROBOTS)
def test_a_ball_over_a_goal_line_is_scored_and_stays_in_the_goal(name, side):
    c = ROBOTS[name]
    after, scored = one_step(c, column(ball=(side * 0.74, 0.05, side * 1.0, 0.0)), (0.0, 0.0))
    assert scored == side
    assert (after[BALL_X], after[BALL_Y]) == pytest.approx(
        (side * (c.half_length + c.ball_radius), 0.05))
    assert (after[BALL_VX], after[BALL_VY]) == (0.0, 0.0)
    again, scored = one_step(c, after[:, None], (0.0, 0.0), scored)
    assert scored == side and again[BALL_X] == after[BALL_X]


@pytest.mark.parametrize('name', ['vss', 'ideal'])
def test_a_robot_driving_into_a_ball_pushes_it(name):
    c = ROBOTS[name]
    gap = c.robot_half_size + c.ball_radius + 0.002
    start = column(wheels=(1.0, 1.0), ball=(gap, 0.0, 0.0, 0.0))
    after, _ = one_step(c, start, (1.0, 1.0))
    assert after[BALL_VX] > 0.5 and abs(after[BALL_VY]) < 1e-12
    if name == 'vss':
        assert after[V_RIGHT] < 1.0  # the movable robot lost the impulse


@pytest.mark.parametrize('name', ROBOTS)
@pytest.mark.parametrize('inside, out', [((0.02, 0.005), (1, 0)), ((-0.005, -0.02), (0, -1))])
def test_a_ball_centre_inside_the_robot_leaves_through_the_nearer_face(name, inside, out):
    c = ROBOTS[name]
    after, _ = one_step(c, column(ball=(*inside, 0.0, 0.0)), (0.0, 0.0))
    face = c.robot_half_size + c.ball_radius
    expected = [face * out[k] if out[k] else inside[k] for k in range(2)]
    assert (after[BALL_X], after[BALL_Y]) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize('name', ROBOTS)
def test_a_ball_hitting_a_corner_turns_a_movable_robot_only(name):
    c = ROBOTS[name]
    half = c.robot_half_size
    start = column(wheels=(0.5, 0.5), ball=(half + 0.02, half + 0.01, -1.0, 0.0))
    after, _ = one_step(c, start, (0.5, 0.5))
    assert after[BALL_VY] != 0.0
    assert (after[V_RIGHT] != after[V_LEFT]) == (name in VSS_PHYSICS)


@pytest.mark.parametrize('name', ROBOTS)
def test_a_ball_pressed_into_a_wall_makes_the_robot_give_way(name):
    c = ROBOTS[name]
    ball_y = c.half_width - c.ball_radius - 0.0005
    robot_y = ball_y - c.ball_radius - c.robot_half_size - 0.0005
    start = column(robot=(0.0, robot_y, math.pi / 2), wheels=(1.0, 1.0), ball=(0.0, ball_y, 0, 0))
    after, _ = one_step(c, start, (1.0, 1.0))
    face_to_ball = after[BALL_Y] - (after[ROBOT_Y] + c.robot_half_size)
    assert face_to_ball >= c.ball_radius - 1e-12
    assert after[BALL_Y] <= c.half_width - c.ball_radius


# -- the control laws ------------------------------------------------------------------------

def test_pulltoy_law_agrees_and_has_the_papers_values():
    rng = np.random.default_rng(3)
    angles = np.concatenate([rng.uniform(-math.pi, math.pi, 500), [0.0, math.pi / 2, math.pi]])
    right, left = pulltoy(angles, 0.8, 1.5)
    reference = np.array([equations.pulltoy(phi, 0.8, 1.5) for phi in angles]).T
    np.testing.assert_allclose(reference, [right, left], rtol=0, atol=1e-12)
    assert equations.pulltoy(0.0, 1.0, 1.0) == (1.0, 1.0)
    assert equations.pulltoy(math.pi / 4, 1.0, 1.0) == pytest.approx((1.0, 0.0), abs=1e-15)
    assert equations.pulltoy(-math.pi / 4, 1.0, 1.0) == pytest.approx((0.0, 1.0), abs=1e-15)
    assert equations.pulltoy(math.pi, 1.0, 1.0) == pytest.approx((1.0, -1.0))


def test_thruster_law_agrees():
    assert equations.thruster(0.5, 0.3, 2.0, 0.075) == pytest.approx(
        tuple(thruster(0.5, 0.3, 2.0, 0.075)))
    assert equations.thruster(0.5, 0.3, 2.0, 0.075) == pytest.approx((0.375, 0.225))


# -- the state index and the rewards -------------------------------------------------------

@pytest.mark.parametrize('name', ['vss', 'ideal', 'wide_slow'])
def test_state_index_agrees(name):
    c = ROBOTS[name]
    space = StateSpace(c)
    states = random_states(c, np.random.default_rng(8), 2000)
    states[[BALL_VX, BALL_VY], ::5] *= 0.03  # some still balls
    index = space.observe(states).index
    reference = [equations.state_index(space, states[:, w]) for w in range(states.shape[1])]
    np.testing.assert_array_equal(reference, index)


def test_state_index_of_a_hand_placed_state():
    space = StateSpace(VSS)
    # Robot at the centre facing the opponent goal, ball 0.2 m ahead of the front edge,
    # rolling away: ball bin 0, ring 1; goal bin 0, ring 2 (d_g = 0.7125 m); away.
    state = column(ball=(VSS.robot_half_size + 0.2, 0.0, 0.5, 0.0))[:, 0]
    assert equations.state_index(space, state) == (((0 * 4 + 1) * 12 + 0) * 4 + 2) * 5 + 1
    assert equations.state_index(space, state) == space.observe(state[:, None]).index[0]


@pytest.mark.parametrize('task', list(Task))
def test_rewards_agree(task):
    c = VSS
    rules = Rewards(task, c)
    rng = np.random.default_rng(9)
    n = 3000
    states = random_states(c, rng, n)
    # Most balls within catching reach of the front edge, at random headings to the goal.
    near = np.arange(n) % 3 != 0
    reach = rng.uniform(0.0, 1.5 * c.catch_distance, n)
    direction = rng.uniform(-math.pi, math.pi, n)
    front_x = states[ROBOT_X] + c.robot_half_size * np.cos(states[ROBOT_YAW])
    front_y = states[ROBOT_Y] + c.robot_half_size * np.sin(states[ROBOT_YAW])
    states[BALL_X, near] = (front_x + reach * np.cos(direction))[near]
    states[BALL_Y, near] = (front_y + reach * np.sin(direction))[near]
    # Some balls in the goals.
    states[BALL_X, ::7] = np.sign(states[BALL_X, ::7]) * (c.half_length + c.ball_radius)
    caught_before = rng.random(n) < 0.5
    kernel_memory = caught_before.copy()
    reward, terminated, success = rules(StateSpace(c).observe(states), states, kernel_memory)
    reference = np.array([equations.reward(rules, states[:, w], caught_before[w])
                          for w in range(n)]).T
    np.testing.assert_array_equal(reference[0], reward)
    np.testing.assert_array_equal(reference[1].astype(bool), terminated)
    np.testing.assert_array_equal(reference[2].astype(bool), success)
    np.testing.assert_array_equal(caught_before | reference[3].astype(bool), kernel_memory)
    assert 0 < success.sum() < n


# -- the Q-learning update ------------------------------------------------------------------

def test_one_transition_moves_q_by_alpha_times_the_td_error():
    table = np.zeros((2, 3))
    table[1, 2] = 2.0
    equations.q_update(table, 0, 1, 1.0, 2, False, 0.5, 0.9)
    assert table[1, 0] == pytest.approx(0.5 * (1.0 + 0.9 * 2.0))
    equations.q_update(table, 1, 0, 1.0, 2, True, 0.5, 0.9)
    assert table[0, 1] == 0.5


def test_batched_update_agrees_bit_for_bit_with_duplicates_averaged():
    rng = np.random.default_rng(4)
    actions, states, n = 3, 5, 200  # a small table: many transitions share an (s, a)
    table = rng.normal(size=(actions, states))
    s = rng.integers(0, states, n)
    a = rng.integers(0, actions, n)
    r = rng.normal(size=n)
    next_s = rng.integers(0, states, n)
    done = rng.random(n) < 0.3
    discount = 0.9 ** rng.integers(1, 4, n)
    reference = table.copy()
    equations.td_update(reference, zip(s.tolist(), a.tolist(), r.tolist(), next_s.tolist(),
                                       done.tolist(), discount.tolist()), 0.1)
    td_update(table, s, a, r, next_s, done, 0.1, discount)
    np.testing.assert_array_equal(reference, table)


def test_two_worlds_on_one_state_action_move_it_by_the_mean_error():
    table = np.zeros((1, 2))
    equations.td_update(table, [(0, 0, 1.0, 1, True, 0.9), (0, 0, 3.0, 1, True, 0.9)], 0.5)
    assert table[0, 0] == 0.5 * 2.0
