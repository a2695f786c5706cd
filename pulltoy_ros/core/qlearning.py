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
    step), i.e. one update towards their average target. The mean is grouped without a
    sort: every world writes its id into a scratch array at its flat (a, s) index, reads
    back the id that stayed (any one of the writers, numpy does not say which, and it does
    not matter), and ``np.bincount`` sums TD errors and counts per surviving id.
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
    of a seeded table is therefore Pulltoy everywhere.
Seeds
    :func:`generators` derives the independent streams of a run from ``LearnerArgs.seed``.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numpy as np

from pulltoy_ros.core.args import Init
from pulltoy_ros.core.episodes import play, Problem, pulltoy_policy


class Generators(NamedTuple):
    """Independent random streams of one run."""

    agent: np.random.Generator  # exploration and tie-breaking
    world: np.random.Generator  # episode starts of the training worlds
    init: np.random.Generator   # starts of the Pulltoy rollouts of the seeded init


def generators(seed: int) -> Generators:
    return Generators(*(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(3)))


def greedy_actions(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    First maximising action of each column of ``values`` (A, N), and whether all A tie.

    Instead of ``argmax(axis=0)`` (slow along the short axis), the maximiser mask is
    weighted by 2**-a and summed: the exponent of the sum is the first maximiser, and
    the sum equals sum(2**-a) exactly when every action ties (exact for A <= 53).
    """
    weights, all_tie = _tie_weights(len(values))
    code = weights @ (values == values.max(axis=0))
    return 1 - np.frexp(code)[1], code == all_tie


@functools.lru_cache(maxsize=8)
def _tie_weights(count: int) -> tuple[np.ndarray, float]:
    """2**-a for a < count, and their sum (the code of an all-tie column)."""
    weights = 0.5 ** np.arange(count)
    return weights, weights.sum()


def select_actions(table: np.ndarray, states: np.ndarray, epsilon: float,
                   rng: np.random.Generator) -> np.ndarray:
    """Epsilon-greedy actions of the (N,) state indices; see the module docstring for ties."""
    # Indices come from StateSpace.observe, always in range: 'clip' skips the bounds check.
    greedy, tied = greedy_actions(np.take(table, states, axis=1, mode='clip'))
    explore = rng.random(len(states)) < epsilon
    random_actions = rng.integers(0, table.shape[0], len(states))
    return np.where(explore | tied, random_actions, greedy)


def td_update(table: np.ndarray, states: np.ndarray, actions: np.ndarray,
              rewards: np.ndarray, next_states: np.ndarray, terminated: np.ndarray,
              alpha: float, discount, scratch: np.ndarray | None = None) -> None:
    """
    Apply eq. (1.3) in place for N transitions, duplicates averaged (module docstring).

    ``rewards`` are the (discounted) rewards collected while the action was held and
    ``discount`` the factor of the bootstrap (gamma**k; a scalar or (N,)). ``table`` must
    be C-contiguous (it is updated through a flat view). ``scratch`` is an intp array of
    ``table.size`` reused between calls (any content).
    """
    if not table.flags.c_contiguous:
        raise ValueError('td_update needs a C-contiguous Q-table')
    flat_table = table.reshape(-1)
    flat = actions * table.shape[1] + states
    bootstrap = np.take(table, next_states, axis=1, mode='clip').max(axis=0)
    bootstrap[terminated] = 0.0
    td_error = rewards + discount * bootstrap - flat_table[flat]
    if len(flat) == 1:
        flat_table[flat] += alpha * td_error
        return
    if scratch is None:
        scratch = np.empty(table.size, dtype=np.intp)
    worlds = np.arange(len(flat))
    scratch[flat] = worlds
    group = scratch[flat]
    if (group == worlds).all():
        flat_table[flat] += alpha * td_error
        return
    counts = np.bincount(group, minlength=len(flat))
    sums = np.bincount(group, weights=td_error, minlength=len(flat))
    heads = np.flatnonzero(counts)
    flat_table[flat[heads]] += alpha * sums[heads] / counts[heads]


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
              terminated: np.ndarray, alpha: float, scratch: np.ndarray | None = None) -> None:
        """Update Q for the decisions of ``worlds`` that end in ``next_index``."""
        td_update(table, self.state[worlds], self.action[worlds], self.reward[worlds],
                  next_index[worlds], terminated[worlds], alpha, self.discount[worlds], scratch)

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
    if problem.args.init_enum is Init.ZERO:
        return table
    args = problem.args
    run = play(problem, pulltoy_policy(problem), args.init_episodes, rng)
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
    pulltoy_action = problem.actions.pulltoy_actions(problem.space.ball_angle_centres())
    table[:] = (1.0 - args.init_gap) * value
    table[pulltoy_action, np.arange(problem.space.size)] = np.maximum(value, PULLTOY_PREFERENCE)
    return table


PULLTOY_PREFERENCE = 1e-3  # Q of the Pulltoy action where Pulltoy earned nothing or never came
