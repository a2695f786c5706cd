"""
Step-by-step Q-learning agent for one world: what the learner node calls every period.

Usage (one control period per call; ``state`` is the (9,) or (9, 1) world state of
:mod:`pulltoy_ros.core.world`, e.g. rebuilt from odometry)::

    agent = Agent(LearnerArgs(task='ball'), WorldConfig())
    result = agent.step(state)      # -> StepResult(angle, reward, done, success, ...)
    publish(result.angle)           # phi_f for the Pulltoy law, radians
    if result.done:                 # agent.last_episode holds the EpisodeResult
        reset_the_sim()             # the next step() starts a new episode

``step`` computes the discrete state and the reward of the period that led to ``state``;
when the discrete state changed (or the episode ended) it applies eq. (1.3) to the
decision that just ended (train mode) and picks a new action, else it holds the action
(see "Decisions" in :mod:`pulltoy_ros.core.qlearning`). The angle is recomputed from the
held action every step (an uneven offset follows the ball).
When the episode ends (terminated or truncated) it returns ``done=True`` and angle 0.0,
and takes no action. A step is one compiled call (``kernels.agent_period``: the same
observation, rewards and update as the trainer's fused step and, when a decision is due,
the trainer's ``kernels.decide`` on the draws of ``qlearning.select_actions``, drawn a
decision ahead); the learner node calls it every period. An agent driving ``World(n=1)``
with the Pulltoy law reproduces ``train(args)`` with ``num_worlds=1`` bit for bit for the
heading-relative action sets (``even``, ``fine``). For ``uneven`` the agent hands out
phi_f as an angle (the learner node publishes it) where the trainer turns the unit vector
to the ball by the offset: the same law, equal to within rounding (an ulp of the wheel
speeds), not bit for bit.

Modes (:class:`Mode`, the words of the learner node's ``mode`` parameter): ``train``
(epsilon-greedy by ``LearnerArgs.epsilon(episodes)``, learning), ``eval`` (greedy: no
exploration, no learning) and ``pulltoy`` (the baseline: the continuous bearing of the
ball, no table use); rewards and episode ends are the same in all three.
"""

from __future__ import annotations

import enum
from pathlib import Path
from typing import NamedTuple

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.control import require_finite
from pulltoy_ros.core.episodes import Problem
from pulltoy_ros.core.errors import ConfigError, parse_choice
from pulltoy_ros.core.qlearning import generators, initial_table
from pulltoy_ros.core.qtable import load_table, save_table
from pulltoy_ros.core.world import STATE_SIZE, WorldConfig

COLUMN = (STATE_SIZE, 1)  # the state's shape in the kernels: world 0 of a batch


class Mode(enum.StrEnum):
    """What :meth:`Agent.step` does with the table; the values are the node parameter's."""

    TRAIN = 'train'
    EVAL = 'eval'              # greedy: no exploration, no learning
    PULLTOY = 'pulltoy'

    @classmethod
    def parse(cls, name: str) -> Mode:
        return parse_choice(cls, name, 'mode')


MODE_CODES = {Mode.TRAIN: kernels.MODE_TRAIN, Mode.EVAL: kernels.MODE_EVAL,
              Mode.PULLTOY: kernels.MODE_PULLTOY}


class StepResult(NamedTuple):
    """Outcome of one :meth:`Agent.step`."""

    angle: float        # phi_f (rad) to publish; 0.0 when done
    reward: float       # reward of the period that led to this state (0 at an episode start)
    done: bool          # the episode ended here (terminated or truncated)
    success: bool       # ended with reward >= 1 at termination
    action: int         # action index chosen, -1 when done
    state_index: int    # discrete state of this step


class EpisodeResult(NamedTuple):
    """One finished episode."""

    episode: int        # 0-based count of this agent's finished episodes
    ret: float          # undiscounted return
    steps: int          # control periods
    success: bool


class Agent:
    """Q-learner for one world; see the module docstring."""

    def __init__(self, args: LearnerArgs, world_config: WorldConfig | None = None,
                 table: np.ndarray | None = None, mode: Mode | str = Mode.TRAIN):
        self.args = args
        self.problem = Problem.from_args(args, world_config)
        self._mode = Mode.parse(mode)
        rngs = generators(args.seed)
        self.rng = rngs.agent
        if table is None:
            table = initial_table(self.problem, rngs.init)
        elif table.shape != self.problem.table_shape:
            raise ConfigError(f'Q-table shape {table.shape} does not match the problem '
                              f'{self.problem.table_shape}')
        self._table = table
        self.episodes = 0
        self.last_episode: EpisodeResult | None = None
        # The running episode and the held decision, in the trainer's per-world rows.
        ints = np.zeros((kernels.INT_ROWS, 1), dtype=np.intp)
        ints[kernels.I_HELD_STATE] = -1
        self._floats = np.zeros((kernels.FLOAT_ROWS, 1))
        self._ints = ints
        self._uniform = np.zeros(1)
        self._random_action = np.zeros(1, dtype=np.int64)
        self._drawn_used = True
        self.draw_ahead()
        # What kernels.agent_period takes after the state, but for the scalars.
        self._arrays = (np.empty((2, 1)), np.full(1, np.nan), self.problem.space.parameters,
                        self.problem.rewards.parameters, table.T, ints, self._floats,
                        self.problem.actions.table, self._uniform, self._random_action)
        self._in_episode = False

    @classmethod
    def load(cls, path: str | Path, args: LearnerArgs, world_config: WorldConfig | None = None,
             mode: Mode | str = Mode.EVAL, allow_other_robot: bool = False) -> Agent:
        """
        Agent over the table in ``path``.

        QTableError if it does not match ``args``, or was trained on another robot than
        ``world_config``'s (unless ``allow_other_robot``).
        """
        world_config = world_config or WorldConfig()
        table, meta = load_table(path, args, world_config.robot, allow_other_robot)
        agent = cls(args, world_config, table, mode)
        agent.episodes = int(meta.get('episodes', 0))
        return agent

    def save(self, path: str | Path) -> None:
        """Write the table atomically, with the episodes trained so far and the robot."""
        save_table(path, self.table, self.args, self.problem.world.robot, episodes=self.episodes)

    @property
    def mode(self) -> Mode:
        return self._mode

    @property
    def table(self) -> np.ndarray:
        """Return the Q-values, action-major (A, S); learning updates them in place."""
        return self._table

    @property
    def episodes(self) -> int:
        """Episodes finished (counting those of the table resumed from)."""
        return self._episodes

    @episodes.setter
    def episodes(self, count: int) -> None:
        # The schedules follow the episode count: worked out once an episode, not a step.
        self._episodes = count
        self._alpha = self.args.step_size(count)
        self._epsilon = self.args.epsilon(count) if self._mode is Mode.TRAIN else 0.0

    @property
    def epsilon(self) -> float:
        return self._epsilon

    @property
    def in_episode(self) -> bool:
        return self._in_episode

    def abandon(self) -> None:
        """Drop the running episode without learning from it (e.g. an external reset)."""
        self._in_episode = False

    def step(self, state) -> StepResult:
        """One control period: learn from the ended decision, choose or hold the action."""
        column = np.asarray(state, dtype=np.float64)
        if column.shape != COLUMN:
            if column.size != STATE_SIZE:
                raise ConfigError(f'state must have {STATE_SIZE} entries, got shape '
                                  f'{column.shape}')
            column = column.reshape(COLUMN)
        period = kernels.agent_period(np.ascontiguousarray(column), *self.period_arguments())
        if period[0] < 0:  # the kernel checks finiteness; this names the bad entries
            require_finite('state', column)
        return self.book(period)

    def period_arguments(self) -> tuple:
        """Return what ``kernels.agent_period`` takes after the state (:meth:`book` its result)."""
        if self._drawn_used:  # the node draws after its step's publish; this is in case not
            self.draw_ahead()
        return self._arrays + (self.args.gamma, self._alpha, self._epsilon,
                               not self._in_episode, MODE_CODES[self._mode])

    def book(self, period: tuple) -> StepResult:
        """Return the :class:`StepResult` of a ``kernels.agent_period`` call on a finite state."""
        index, reward, terminated, truncated, success, action, angle, self._drawn_used = period
        if terminated or truncated:
            self.last_episode = EpisodeResult(
                self.episodes, float(self._floats[kernels.F_RETURN, 0]),
                int(self._ints[kernels.I_STEPS, 0]), success)
            self.episodes += 1
            self._in_episode = False
            return StepResult(0.0, reward, True, success, -1, index)
        self._in_episode = True
        if action < 0:  # Mode.PULLTOY: the bearing of the ball
            action = int(self.problem.actions.pulltoy_actions(angle))
        return StepResult(angle, reward, False, False, action, index)

    def draw_ahead(self) -> None:
        """
        Draw the next decision's numbers if the last were used, as qlearning.select_actions does.

        Drawn ahead, so that a step is one compiled call, and called by the learner node
        once the step's angle is out; the sequence is the same, as nothing else draws from
        ``rng`` (a scalar draw gives the number one of size 1 would, at a third of the cost).
        """
        if self._drawn_used:
            self._uniform[0] = self.rng.random()
            self._random_action[0] = self.rng.integers(0, self._table.shape[0])
            self._drawn_used = False
