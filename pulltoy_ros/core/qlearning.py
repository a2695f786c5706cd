"""
Tabular Q-learning, eq. (1.3), batched over N worlds, and the initial tables.

Table
    A float64 array of shape (num_actions, num_states), action-major like the
    component-major world state: the per-state reductions (max over actions) then run
    along contiguous rows, about 15x faster than across a (states, actions) layout.
Decisions (held actions)
    A world chooses an action when it enters a discrete state (or starts an episode) and
    holds it while the state index stays the same; each control period still recomputes
    phi_f from the held action (an uneven offset follows the ball). At 40 Hz a robot stays
    in one coarse cell for many periods, and per-period self-loop updates (s' = s) only
    pull Q(s, a) towards gamma * Q(s, .). So the update is the semi-MDP form of eq. (1.3)
    over the k periods the action was held:
    ``Q(s, a) += alpha * (R + gamma**k * max_a' Q(s', a') - Q(s, a))`` with
    ``R = sum_i gamma**i r_(i+1)``; k = 1 is eq. (1.3) exactly. A terminated transition
    bootstraps 0, a truncated one (time limit) bootstraps from s'. docs/learning.md has
    the measured comparison with per-period decisions.
Duplicates
    When several worlds update the same (s, a) in one batched step, the entry moves by
    alpha times the *mean* of their TD errors (all computed from the table before the
    step), i.e. one update towards their average target: the kernels
    (:func:`pulltoy_ros.core.kernels.apply_td`) sum the TD errors and counts per (s, a) in
    world order in zeroed scratch arrays of the table's size.
Action choice
    Epsilon-greedy. Ties of the greedy action are broken uniformly at random for rows whose
    values are all equal (an untrained zero row is a random policy, not "action 0"); a
    partial tie keeps the lowest index. Each call draws the same numbers from the
    generator (N uniforms, N action indices) whatever epsilon is, so runs are reproducible.
Initial values
    ``zero``: all 0. ``pulltoy``: the plain Pulltoy policy (continuous angle to the ball)
    is rolled out for ``init_episodes`` episodes with the task's reward; Q[s, pulltoy
    action of s] = mean discounted return from the entries into s, the other actions
    ``(1 - init_gap)`` times that; states Pulltoy never entered or earned nothing from get
    ``PULLTOY_PREFERENCE`` for the Pulltoy action and 0 for the others. The greedy policy
    of a seeded table is therefore Pulltoy everywhere. ``switching``: the same from
    rollouts of the hand-made Ball-To-Goal controller
    (:func:`~pulltoy_ros.core.episodes.switching_policy`), whose action in a state is the
    one it took most often on entering it (offset 0 everywhere for ``uneven`` with target
    ``switch``; unvisited states: the Pulltoy action).
Seeds
    :func:`generators` derives the independent streams of a run from ``LearnerArgs.seed``.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.args import Init
from pulltoy_ros.core.episodes import play, Problem, pulltoy_policy, switching_policy


class Generators(NamedTuple):
    """Independent random streams of one run."""

    agent: np.random.Generator  # exploration and tie-breaking
    world: np.random.Generator  # episode starts of the training worlds
    init: np.random.Generator   # starts of the Pulltoy rollouts of the seeded init


def generators(seed: int) -> Generators:
    return Generators(*(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3)))


def greedy_actions(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First maximising action of each column of ``values`` (A, N), and whether all A tie."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    columns = np.arange(values.shape[1])
    greedy = np.empty(values.shape[1], dtype=np.intp)
    tied = np.empty(values.shape[1], dtype=np.bool_)
    kernels.greedy_columns(values.T, columns, greedy, tied)  # kernels read (S, A)
    return greedy, tied


def select_actions(table: np.ndarray, states: np.ndarray, epsilon: float,
                   rng: np.random.Generator) -> np.ndarray:
    """Epsilon-greedy actions of the (N,) state indices; see the module docstring for ties."""
    uniforms = rng.random(len(states))
    random_actions = rng.integers(0, table.shape[0], len(states))
    actions = np.empty(len(states), dtype=np.intp)
    kernels.choose_actions(np.ascontiguousarray(table, dtype=np.float64).T,
                           np.ascontiguousarray(states, dtype=np.intp), uniforms,
                           random_actions, float(epsilon), actions)
    return actions


def td_update(table: np.ndarray, states: np.ndarray, actions: np.ndarray,
              rewards: np.ndarray, next_states: np.ndarray, terminated: np.ndarray,
              alpha: float, discount) -> None:
    """
    Apply eq. (1.3) in place for N transitions, duplicates averaged (module docstring).

    ``rewards`` are the (discounted) rewards collected while the action was held and
    ``discount`` the factor of the bootstrap (gamma**k; a scalar or (N,)). ``table`` must
    be a C-contiguous float64 array.
    """
    if not table.flags.c_contiguous or table.dtype != np.float64:
        raise ValueError('td_update needs a C-contiguous float64 Q-table')
    states, actions, next_states = (np.ascontiguousarray(a, dtype=np.intp)
                                    for a in (states, actions, next_states))
    rewards = np.ascontiguousarray(rewards, dtype=np.float64)
    discount = np.ascontiguousarray(np.broadcast_to(discount, states.shape), dtype=np.float64)
    errors = np.empty(len(states))
    values = table.T  # the kernels read (S, A); updates land in ``table``
    kernels.td_errors(values, states, actions, rewards, next_states,
                      np.ascontiguousarray(terminated, dtype=np.bool_), discount, errors)
    kernels.apply_td(values, states, actions, errors, float(alpha), *td_scratch(table.size))


@functools.lru_cache(maxsize=4)
def td_scratch(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Zeroed sums and counts for the duplicate rule; the kernels leave them zeroed."""
    return np.zeros(size), np.zeros(size, dtype=np.int64)


class HeldActions:
    """Per-world decision in progress: state, action, discounted reward and gamma**k."""

    def __init__(self, n: int, gamma: float):
        self.gamma = gamma
        self.state = np.full(n, -1, dtype=np.intp)
        self.action = np.zeros(n, dtype=np.intp)
        self.reward = np.zeros(n)
        self.discount = np.ones(n)

    def collect(self, reward: np.ndarray) -> None:
        """Add one period's reward to every held decision."""
        self.reward += self.discount * reward
        self.discount *= self.gamma

    def due(self, next_index: np.ndarray, done: np.ndarray) -> np.ndarray:
        """Return the worlds whose decision ends: new state index, or episode over."""
        return (done | (next_index != self.state)).nonzero()[0]

    def learn(self, table: np.ndarray, worlds: np.ndarray, next_index: np.ndarray,
              terminated: np.ndarray, alpha: float) -> None:
        """Update Q for the decisions of ``worlds`` that end in ``next_index``."""
        if len(worlds) == 0:  # most steps of one world hold their decision
            return
        td_update(table, self.state[worlds], self.action[worlds], self.reward[worlds],
                  next_index[worlds], terminated[worlds], alpha, self.discount[worlds])

    def choose(self, table: np.ndarray, worlds: np.ndarray, index: np.ndarray,
               epsilon: float, rng: np.random.Generator) -> None:
        """Take new epsilon-greedy decisions for ``worlds`` in their current state ``index``."""
        if len(worlds) == 0:
            return
        states = index[worlds]
        self.action[worlds] = select_actions(table, states, epsilon, rng)
        self.state[worlds] = states
        self.reward[worlds] = 0.0
        self.discount[worlds] = 1.0


def initial_table(problem: Problem, rng: np.random.Generator) -> np.ndarray:
    """Zero table, or the Pulltoy-seeded one (module docstring), as LearnerArgs.init says."""
    table = np.zeros(problem.table_shape)
    if problem.args.init is Init.ZERO:
        return table
    args = problem.args
    switching = problem.args.init is Init.SWITCHING
    policy = (switching_policy if switching else pulltoy_policy)(problem)
    run = play(problem, policy, args.init_episodes, rng)
    # Discounted return from every step, backwards; 0 past each world's episode end.
    returns = np.zeros(run.index.shape)
    following = np.zeros(run.index.shape[1])
    for t in range(len(run.index) - 1, -1, -1):
        following = np.where(run.active[t], run.reward[t] + args.gamma * following, 0.0)
        returns[t] = following
    # Values at entry into a state, as the held-action updates use them.
    entry = np.ones(run.index.shape, dtype=bool)
    entry[1:] = run.index[1:] != run.index[:-1]
    visits = run.index[run.active & entry]
    counts = np.bincount(visits, minlength=problem.space.size)
    sums = np.bincount(visits, weights=returns[run.active & entry],
                       minlength=problem.space.size)
    value = np.where(counts > 0, sums / np.maximum(counts, 1), 0.0)
    preferred = problem.actions.pulltoy_actions(problem.space.ball_angle_centres())
    if switching:
        taken = np.bincount(run.action[run.active & entry] * problem.space.size + visits,
                            minlength=table.size).reshape(table.shape)
        preferred = np.where(counts > 0, taken.argmax(axis=0), preferred)
    table[:] = (1.0 - args.init_gap) * value
    table[preferred, np.arange(problem.space.size)] = np.maximum(value, PULLTOY_PREFERENCE)
    return table


PULLTOY_PREFERENCE = 1e-3  # Q of the seeding action where it earned nothing or never came
