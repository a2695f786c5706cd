"""Eq. (1.3) against hand-computed steps, the duplicate rule, action choice, initial tables."""

from __future__ import annotations

import numpy as np

from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.episodes import Problem
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.qlearning import (
    generators, greedy_actions, HeldActions, initial_table, select_actions, td_update)
import pytest

ALPHA, GAMMA = 0.5, 0.9


def small_table():
    """3 actions x 4 states, action-major."""
    return np.array([[0.0, 1.0, 0.2, 0.0],
                     [0.5, 0.0, 0.8, 0.0],
                     [0.1, 0.3, 0.4, 0.0]])


def update(table, s, a, r, s_next, terminated):
    td_update(table, np.array(s), np.array(a), np.array(r, dtype=float), np.array(s_next),
              np.array(terminated), ALPHA, GAMMA)


def test_update_matches_a_hand_computed_step():
    table = small_table()
    update(table, [0], [1], [1.0], [2], [False])
    # Q(0, 1) = 0.5 + 0.5 * (1 + 0.9 * max(0.2, 0.8, 0.4) - 0.5) = 0.5 + 0.5 * 1.22
    assert table[1, 0] == pytest.approx(1.11)
    expected = small_table()
    expected[1, 0] = table[1, 0]
    np.testing.assert_array_equal(table, expected)


def test_terminated_transition_bootstraps_zero_truncated_bootstraps():
    terminated = small_table()
    update(terminated, [0], [1], [1.0], [2], [True])
    assert terminated[1, 0] == pytest.approx(0.5 + 0.5 * (1.0 - 0.5))
    truncated = small_table()
    update(truncated, [0, 3], [1, 0], [1.0, 0.0], [2, 2], [False, False])
    assert truncated[1, 0] == pytest.approx(1.11)
    assert truncated[0, 3] == pytest.approx(0.5 * 0.9 * 0.8)


def test_duplicate_state_actions_move_by_the_mean_td_error():
    table = small_table()
    # Three worlds update Q(0, 1); one updates Q(3, 2); targets from the old table.
    update(table, [0, 3, 0, 0], [1, 2, 1, 1], [1.0, 0.0, 0.0, 2.0], [2, 1, 3, 3],
           [False, True, True, True])
    errors = [1.0 + 0.9 * 0.8 - 0.5, 0.0 - 0.5, 2.0 - 0.5]
    assert table[1, 0] == pytest.approx(0.5 + ALPHA * np.mean(errors))
    assert table[2, 3] == pytest.approx(0.0)


def test_duplicate_rule_does_not_depend_on_world_order():
    rng = np.random.default_rng(3)
    s = rng.integers(0, 4, 200)
    a = rng.integers(0, 3, 200)
    r = rng.random(200)
    s_next = rng.integers(0, 4, 200)
    done = rng.random(200) < 0.3
    first, second = small_table(), small_table()
    td_update(first, s, a, r, s_next, done, ALPHA, GAMMA)
    order = rng.permutation(200)
    td_update(second, s[order], a[order], r[order], s_next[order], done[order], ALPHA, GAMMA)
    np.testing.assert_allclose(first, second, rtol=0, atol=1e-12)


def test_update_refuses_a_non_contiguous_table():
    with pytest.raises(ValueError, match='C-contiguous'):
        td_update(np.zeros((4, 3)).T, np.array([0]), np.array([0]), np.array([1.0]),
                  np.array([0]), np.array([True]), ALPHA, GAMMA)


def test_greedy_action_is_the_first_maximiser_and_full_ties_are_flagged():
    values = np.array([[0.0, 1.0, 0.3, 0.0],
                       [0.5, 1.0, 0.3, 0.0],
                       [0.5, 0.2, 0.3, 0.0]])
    greedy, tied = greedy_actions(values)
    np.testing.assert_array_equal(greedy, [1, 0, 0, 0])
    np.testing.assert_array_equal(tied, [False, False, True, True])


def test_zero_table_gives_a_uniform_random_policy():
    rng = np.random.default_rng(0)
    actions = select_actions(np.zeros((8, 5)), np.zeros(40000, dtype=np.intp), 0.0, rng)
    counts = np.bincount(actions, minlength=8)
    assert counts.min() > 4500 and counts.max() < 5500


def test_epsilon_zero_is_greedy_and_one_is_random():
    table = np.zeros((4, 2))
    table[2, :] = 1.0
    states = np.array([0, 1] * 500)
    rng = np.random.default_rng(1)
    np.testing.assert_array_equal(select_actions(table, states, 0.0, rng), 2)
    random = select_actions(table, states, 1.0, rng)
    assert 150 < np.sum(random == 2) < 350


def test_same_seed_same_streams():
    first, second = generators(7), generators(7)
    for a, b in zip(first, second):
        np.testing.assert_array_equal(a.random(5), b.random(5))
    assert not np.array_equal(generators(7).agent.random(5), generators(7).world.random(5))


def test_pulltoy_seeded_table_ranks_the_pulltoy_action_first_everywhere():
    for actions in ('uneven', 'even'):
        args = LearnerArgs(actions=actions, init_episodes=256)
        problem = Problem.from_args(args)
        table = initial_table(problem, generators(1).init)
        pulltoy = problem.actions.pulltoy_actions(problem.space.ball_angle_centres())
        greedy, tied = greedy_actions(table)
        np.testing.assert_array_equal(greedy, pulltoy)
        assert not tied.any()
        assert table.max() <= 1.0 and table[pulltoy, np.arange(table.shape[1])].min() > 0


def test_zero_init_is_all_zero():
    problem = Problem.from_args(LearnerArgs(init='zero'))
    table = initial_table(problem, generators(1).init)
    assert table.shape == (8, 11520) and not table.any()


def test_learner_args_are_checked():
    with pytest.raises(ConfigError, match='alpha'):
        LearnerArgs(alpha=1.5)
    with pytest.raises(ConfigError, match='zero, pulltoy'):
        LearnerArgs(init='random')
    with pytest.raises(ConfigError, match='goal_edges'):
        LearnerArgs(goal_edges=(1.0, 0.5))
    assert LearnerArgs(epsilon_start=0.5, epsilon_end=0.1,
                       epsilon_decay_episodes=10).epsilon(5) == pytest.approx(0.3)


def test_held_decision_updates_once_with_the_discounted_sum_when_the_state_changes():
    table = small_table()
    held = HeldActions(1, GAMMA)
    held.choose(table, np.array([0]), np.array([2]), 0.0, np.random.default_rng(0))
    assert held.action[0] == 1 and held.state[0] == 2  # argmax of column 2
    not_done = np.array([False])
    for reward in (0.0, 1.0):  # two periods in state 2: nothing learned yet
        held.collect(np.array([reward]))
        assert held.due(np.array([2]), not_done).size == 0
    held.collect(np.array([0.5]))
    due = held.due(np.array([0]), not_done)
    np.testing.assert_array_equal(due, [0])
    held.learn(table, due, np.array([0]), not_done, ALPHA)
    collected = 0.0 + GAMMA * 1.0 + GAMMA ** 2 * 0.5
    target = collected + GAMMA ** 3 * 0.5  # max of column 0
    assert table[1, 2] == pytest.approx(0.8 + ALPHA * (target - 0.8))


def test_episode_end_ends_the_decision_even_in_the_same_state():
    held = HeldActions(2, GAMMA)
    held.choose(small_table(), np.array([0, 1]), np.array([3, 3]), 0.0,
                np.random.default_rng(0))
    np.testing.assert_array_equal(held.due(np.array([3, 3]), np.array([False, True])), [1])
