"""
The four tasks of section 1.5: rewards eq. (1.4)-(1.6), episode ends and time limits.

``caught``: d_b < ``WorldConfig.catch_distance`` (from the front edge centre).
``near``: d_g < ``goal_reach`` (default 0.2 m, front edge centre to the opponent goal
centre; the paper's "d_g < 20", read as cm). ``scored`` / ``own goal``: the ball centre is
past a goal line inside its mouth (derived from the state, so a node that only sees
odometry gets the same events).

==============  ===========  ===========================================  =============
task            scenario     reward and termination                       time limit
==============  ===========  ===========================================  =============
ball            random       1 and terminal at catch                      5 s
ball_to_goal    random       1 at the first catch of the episode (not     12 s
                             terminal, paid once); 2 and terminal when
                             caught and near, or when the ball is
                             scored; own goal: terminal, 0
offense         random       terminal at catch: 2 if near, 1 if the       6 s
                             heading is within 30 deg of the direction
                             to the opponent goal, else 0; scored: 2,
                             own goal: 0, both terminal
defense         defense      terminal at catch: 2 if near, 1 if the       6 s
                             angle at the ball between robot centre and
                             own goal centre is < 30 deg, else 0; own
                             goal: terminal, 0; scored: terminal, 2
==============  ===========  ===========================================  =============

Running out of time is a truncation (the trainer bootstraps from it), not a termination.
An episode is a success when it terminates with a reward >= 1.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.discretize import Observation, StateSpace
from pulltoy_ros.core.errors import ConfigError, parse_choice
from pulltoy_ros.core.world import Scenario, STATE_SIZE, WorldConfig

CRITERION_ANGLE = math.radians(30.0)


class Task(enum.StrEnum):
    """Names of the tasks."""

    BALL = 'ball'
    BALL_TO_GOAL = 'ball_to_goal'
    OFFENSE = 'offense'
    DEFENSE = 'defense'

    @classmethod
    def parse(cls, name: str) -> Task:
        return parse_choice(cls, name, 'task')

    @property
    def scenario(self) -> Scenario:
        return Scenario.DEFENSE if self is Task.DEFENSE else Scenario.RANDOM

    @property
    def time_limit(self) -> float:
        """Seconds before an episode is truncated."""
        return TIME_LIMITS[self]


TIME_LIMITS = {Task.BALL: 5.0, Task.BALL_TO_GOAL: 12.0, Task.OFFENSE: 6.0, Task.DEFENSE: 6.0}


TASK_CODES = {Task.BALL: kernels.TASK_BALL, Task.BALL_TO_GOAL: kernels.TASK_BALL_TO_GOAL,
              Task.OFFENSE: kernels.TASK_OFFENSE, Task.DEFENSE: kernels.TASK_DEFENSE}


@dataclasses.dataclass(frozen=True)
class Rewards:
    """Reward rules of one task in one world configuration (computed by kernels.reward_of)."""

    task: Task
    world: WorldConfig
    goal_reach: float = 0.2

    def __post_init__(self):
        if not (math.isfinite(self.goal_reach) and self.goal_reach > 0):
            raise ConfigError(f'goal_reach must be finite and > 0, got {self.goal_reach!r}')
        r = np.zeros(kernels.REWARDS_SIZE)
        r[kernels.R_TASK] = TASK_CODES[self.task]
        r[kernels.R_CATCH] = self.world.catch_distance
        r[kernels.R_REACH] = self.goal_reach
        r[kernels.R_HALF_LENGTH] = self.world.half_length
        r[kernels.R_GOAL_HALF_WIDTH] = self.world.goal_width / 2
        r[kernels.R_OWN_GOAL_X], r[kernels.R_OWN_GOAL_Y] = self.world.own_goal
        r[kernels.R_CRITERION_TAN] = math.tan(CRITERION_ANGLE)
        r[kernels.R_CRITERION_COS_SQUARED] = math.cos(CRITERION_ANGLE) ** 2
        r[kernels.R_TIME_LIMIT] = self.time_limit_steps
        object.__setattr__(self, 'parameters', r)  # the kernels' R_* vector
        # The goal vector of the offense criterion is measured as the observation does.
        object.__setattr__(self, '_space', StateSpace(self.world))

    @property
    def time_limit_steps(self) -> int:
        """Control periods before truncation."""
        return max(1, round(self.task.time_limit / self.world.control_period))

    def __call__(self, obs: Observation, state: np.ndarray, caught_before: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Reward, terminated and success of the transition into ``obs`` / ``state``.

        ``caught_before`` (bool, (N,)) is the per-episode memory of a first catch; it is
        updated in place and must be cleared when an episode starts.
        """
        state = np.ascontiguousarray(state, dtype=np.float64)
        if state.ndim != 2 or state.shape[0] != STATE_SIZE:
            raise ConfigError(f'state must have shape ({STATE_SIZE}, N), got {state.shape}')
        n = state.shape[1]
        out = np.empty((3, n))
        kernels.rewards_worlds(state, np.empty((2, n)), np.full(n, np.nan),
                               self._space.parameters, self.parameters,
                               np.stack([obs.ball_distance, obs.goal_distance]), caught_before,
                               out)
        return out[0], out[1] != 0, out[2] != 0
