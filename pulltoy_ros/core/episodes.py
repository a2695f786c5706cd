"""
One learning problem (state space, actions, rewards) and the loops that run it in N worlds.

:class:`Problem` bundles what :class:`~pulltoy_ros.core.args.LearnerArgs` selects.
:class:`EpisodeTracker` is the per-world episode bookkeeping (steps, return, first-catch
memory, truncation) of the step-by-step agent (N = 1) and of :func:`play` (one episode
per world from seeded starts, for evaluation and the Pulltoy rollouts); the trainer keeps
the same numbers inside its compiled step (:mod:`pulltoy_ros.core.trainer`), its starts
coming from :class:`Starts`.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, NamedTuple

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.actions import ActionSet
from pulltoy_ros.core.args import LearnerArgs, Target
from pulltoy_ros.core.control import pulltoy
from pulltoy_ros.core.discretize import Observation, StateSpace
from pulltoy_ros.core.tasks import Rewards, Task
from pulltoy_ros.core.world import Scenario, World, WorldConfig


@dataclasses.dataclass(frozen=True, eq=False)
class Problem:
    """State space, action set and reward rules selected by one ``LearnerArgs``."""

    args: LearnerArgs
    world: WorldConfig
    task: Task
    space: StateSpace
    actions: ActionSet
    rewards: Rewards

    @classmethod
    def from_args(cls, args: LearnerArgs, world: WorldConfig | None = None) -> Problem:
        world = world or WorldConfig()
        switch = world.catch_distance if args.target is Target.SWITCH else 0.0
        return cls(args, world, args.task,
                   StateSpace(world, args.ball_edges, args.goal_edges, args.still_speed),
                   ActionSet.make(args.actions, switch),
                   Rewards(args.task, world, args.goal_reach))

    @property
    def scenario(self) -> Scenario:
        """Where episodes start: ``LearnerArgs.scenario``, else the task's own."""
        return self.args.scenario or self.task.scenario

    @property
    def table_shape(self) -> tuple[int, int]:
        """(num_actions, num_states): the Q-table is action-major."""
        return self.actions.size, self.space.size

    @property
    def time_limit_steps(self) -> int:
        """Control periods before truncation."""
        return self.rewards.time_limit_steps

    def observe(self, state: np.ndarray) -> Observation:
        return self.space.observe(state)

    def wheels(self, phi_f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wheel speeds (v_right, v_left) of the Pulltoy law towards angle ``phi_f``."""
        return pulltoy(phi_f, self.args.speed, self.args.gain)

    def action_wheels(self, actions: np.ndarray, world: World) -> tuple[np.ndarray, np.ndarray]:
        """
        Wheel speeds of each world of ``world`` under its action index (N,).

        The trainer's own mapping (kernels.action_wheels: the action's direction from the
        robot-frame vectors, no angle), so the same actions drive the same bits.
        """
        state, _, heading, heading_yaw, _, _ = world.arrays
        wheels = np.empty((2, world.n))
        kernels.action_wheels_worlds(state, heading, heading_yaw, self.space.parameters,
                                     self.actions.table, np.ascontiguousarray(actions,
                                                                              dtype=np.intp),
                                     self.args.gain * self.args.speed, wheels)
        return wheels[0], wheels[1]


class Transition(NamedTuple):
    """Outcome of one control period in each world, (N,) arrays."""

    reward: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    success: np.ndarray
    done: np.ndarray


class Episodes(NamedTuple):
    """Finished episodes: return, success and length, (k,) arrays."""

    returns: np.ndarray
    success: np.ndarray
    steps: np.ndarray


class EpisodeTracker:
    """Steps, return and first-catch memory of the running episode of N worlds."""

    def __init__(self, problem: Problem, n: int):
        self.problem = problem
        self.steps = np.zeros(n, dtype=np.int64)
        self.returns = np.zeros(n)
        self.caught_before = np.zeros(n, dtype=bool)

    def start(self, index=slice(None)) -> None:
        """Begin new episodes in the worlds ``index`` (all by default)."""
        self.steps[index] = 0
        self.returns[index] = 0.0
        self.caught_before[index] = False

    def advance(self, obs: Observation, state: np.ndarray) -> Transition:
        """Reward and episode end of the control period that led to ``obs`` / ``state``."""
        reward, terminated, success = self.problem.rewards(obs, state, self.caught_before)
        self.steps += 1
        self.returns += reward
        truncated = (self.steps >= self.problem.time_limit_steps) & ~terminated
        return Transition(reward, terminated, truncated, success, terminated | truncated)

    def finished(self, index: np.ndarray, success: np.ndarray) -> Episodes:
        return Episodes(self.returns[index].copy(), success[index].copy(),
                        self.steps[index].copy())


class Starts:
    """
    Episode starts drawn ``batch`` at a time from ``rng`` and handed out in order.

    The trainer's compiled step restarts finished worlds from :attr:`pool` columns, from
    :attr:`cursor` on, so starts are drawn a whole batch at a time (a ``ball`` batch of
    4096 worlds restarts about 130 a step). Batch 1 draws exactly what ``World.reset``
    draws.
    """

    def __init__(self, problem: Problem, world: World, rng: np.random.Generator, batch: int):
        self.problem = problem
        self.world = world
        self.rng = rng
        self.batch = batch
        self.pool = np.zeros((world.state.shape[0], 0))
        self.cursor = 0

    def reserve(self, count: int) -> None:
        """Make sure that ``count`` starts are left past the cursor (draws in batches)."""
        while self.pool.shape[1] - self.cursor < count:
            fresh = self.world.starts(self.rng, self.problem.scenario, self.batch)
            self.pool = np.ascontiguousarray(np.concatenate(
                [self.pool[:, self.cursor:], fresh], axis=1))
            self.cursor = 0

    def take(self, count: int) -> np.ndarray:
        """Return the next ``count`` starts, (9, count) states."""
        self.reserve(count)
        taken = self.pool[:, self.cursor:self.cursor + count]
        self.cursor += count
        return taken


# A policy maps the observation of N worlds to (action indices, phi_f angles).
Policy = Callable[[Observation], tuple[np.ndarray, np.ndarray]]


class Play(NamedTuple):
    """One episode per world from seeded starts; per-step logs are (T, N) arrays."""

    episodes: Episodes
    index: np.ndarray     # state index before each step
    action: np.ndarray    # action index the policy labelled each step with
    reward: np.ndarray    # reward of each step, 0 once the world's episode is over
    active: np.ndarray    # world still in its episode at that step
    states: np.ndarray | None  # (T + 1, 9, N) world states when recorded
    commands: np.ndarray | None = None  # (T, 2, N) commanded wheel speeds, with the states


def play(problem: Problem, policy: Policy, n: int, rng: np.random.Generator,
         record_states: bool = False) -> Play:
    """Run one episode in each of n worlds started from ``rng``; worlds run to the longest."""
    world = World(problem.world, n)
    world.reset(rng, problem.scenario)
    tracker = EpisodeTracker(problem, n)
    obs = problem.observe(world.state)
    active = np.ones(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    returns = np.zeros(n)
    steps = np.zeros(n, dtype=np.int64)
    indices, actions, rewards, actives = [], [], [], []
    states = [world.state.copy()] if record_states else None
    commands = []
    while active.any():
        action, phi_f = policy(obs)
        actions.append(action)
        wheels = problem.wheels(phi_f)
        world.step(*wheels)
        next_obs = problem.observe(world.state)
        transition = tracker.advance(next_obs, world.state)
        indices.append(obs.index)
        rewards.append(np.where(active, transition.reward, 0.0))
        actives.append(active.copy())
        ending = active & transition.done
        success[ending] = transition.success[ending]
        returns[ending] = tracker.returns[ending]
        steps[ending] = tracker.steps[ending]
        active &= ~transition.done
        obs = next_obs
        if states is not None:
            states.append(world.state.copy())
            commands.append(np.broadcast_to(wheels, (2, n)))
    return Play(Episodes(returns, success, steps), np.array(indices), np.array(actions),
                np.array(rewards), np.array(actives), None if states is None else np.array(states),
                None if states is None else np.array(commands))


def pulltoy_policy(problem: Problem) -> Policy:
    """Plain Pulltoy to the ball: the continuous ball bearing, labelled with its action."""
    def policy(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        return problem.actions.pulltoy_actions(obs.ball_angle), obs.ball_angle
    return policy


def switching_policy(problem: Problem) -> Policy:
    """
    Return the paper's hand-made Ball-To-Goal controller: Pulltoy to the ball, then the goal.

    "Motor control of Pulltoy version had to change target as To-Ball or To-Goal task":
    the continuous ball bearing until the ball is caught (d_b < the catch distance of the
    rewards), the opponent goal's bearing while it stays caught. Labelled with the action
    nearest to that angle (offset 0 of ``uneven`` with target ``switch``).
    """
    catch = problem.world.catch_distance

    def policy(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        angle = np.where(obs.ball_distance < catch, obs.goal_angle, obs.ball_angle)
        return problem.actions.nearest(angle, obs), angle
    return policy
