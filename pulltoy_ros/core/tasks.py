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

from pulltoy_ros.core.discretize import Observation
from pulltoy_ros.core.errors import ConfigError, parse_choice
from pulltoy_ros.core.world import BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, Scenario, WorldConfig

CRITERION_ANGLE = math.radians(30.0)


class Task(enum.Enum):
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


@dataclasses.dataclass(frozen=True)
class Rewards:
    """Reward rules of one task in one world configuration."""

    task: Task
    world: WorldConfig
    goal_reach: float = 0.2

    def __post_init__(self):
        if not (math.isfinite(self.goal_reach) and self.goal_reach > 0):
            raise ConfigError(f'goal_reach must be finite and > 0, got {self.goal_reach!r}')

    def __call__(self, obs: Observation, state: np.ndarray, caught_before: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """
        Reward, terminated and success of the transition into ``obs`` / ``state``.

        ``caught_before`` (bool, (N,)) is the per-episode memory of a first catch; it is
        updated in place and must be cleared when an episode starts.
        """
        caught = obs.ball_distance < self.world.catch_distance
        if self.task is Task.BALL:
            reward = caught.astype(float)
            return reward, caught, caught
        near = obs.goal_distance < self.goal_reach
        scored, own_goal = self.goal_events(state)
        if self.task is Task.BALL_TO_GOAL:
            win = (caught & near) | scored
            first = caught & ~caught_before & ~win
            caught_before |= caught
            reward = 2.0 * win + first
            return reward, win | own_goal, win
        if self.task is Task.OFFENSE:
            good = np.abs(obs.goal_angle) < CRITERION_ANGLE
        else:
            good = self.between_ball_and_own_goal(state)
        reward = np.where(near | scored, 2.0, good.astype(float)) * (caught | scored)
        terminated = caught | scored | own_goal
        return reward, terminated, reward >= 1.0

    def goal_events(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(scored, own goal): the ball centre past the opponent / own goal line, in the mouth."""
        half = self.world.half_length
        in_mouth = np.abs(state[BALL_Y]) < self.world.goal_width / 2
        return in_mouth & (state[BALL_X] >= half), in_mouth & (state[BALL_X] <= -half)

    def between_ball_and_own_goal(self, state: np.ndarray) -> np.ndarray:
        """Angle at the ball between robot centre and own goal centre below 30 deg."""
        goal_x, goal_y = self.world.own_goal
        rx = state[ROBOT_X] - state[BALL_X]
        ry = state[ROBOT_Y] - state[BALL_Y]
        gx = goal_x - state[BALL_X]
        gy = goal_y - state[BALL_Y]
        dot = rx * gx + ry * gy
        # cos(angle) > cos(30 deg), squared to avoid the square roots (dot must be > 0).
        limit = math.cos(CRITERION_ANGLE) ** 2
        return (dot > 0) & (dot * dot > limit * (rx * rx + ry * ry) * (gx * gx + gy * gy))
