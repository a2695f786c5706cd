"""
Vectorized Q-learning over ``num_worlds`` worlds with autoreset (the ``pulltoy train`` core).

Every step: one Pulltoy period under each world's held action, rewards, the batched
eq. (1.3) update for the worlds whose decision ended (new state index or episode end, see
:mod:`pulltoy_ros.core.qlearning`), restart of the finished worlds from the task's
scenario, then new epsilon-greedy decisions (epsilon by episodes completed) for them.
All but the decisions' random numbers is one compiled loop over the worlds
(:func:`pulltoy_ros.core.kernels.train_step`, the same world step, observation, rewards
and update as the step-by-step :class:`~pulltoy_ros.core.agent.Agent`); the random
numbers come from the agent's numpy generator, drawn as
:func:`~pulltoy_ros.core.qlearning.select_actions` draws them, and go into
:func:`~pulltoy_ros.core.kernels.decide`. The action mapping
(:attr:`~pulltoy_ros.core.actions.ActionSet.table`), the reward rules
(:attr:`~pulltoy_ros.core.tasks.Rewards.parameters`) and the learning constants reach the
kernel as plain arrays.
Finished episodes are appended to the learning curve in world order within a step;
training stops at the first step that brings the count to ``episodes`` (so it may
overshoot by fewer than ``num_worlds``). Every ``eval_every`` episodes the
greedy policy is evaluated on ``eval_starts`` fixed starts drawn from ``eval_seed``
(:func:`evaluate`), which never touches the training random streams.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Callable

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.compiled import compile_kernels
from pulltoy_ros.core.discretize import Observation
from pulltoy_ros.core.episodes import Play, play, Policy, Problem, pulltoy_policy, Starts
from pulltoy_ros.core.qlearning import generators, HeldActions, initial_table
from pulltoy_ros.core.rows import world_rows
from pulltoy_ros.core.world import World, WorldConfig


@dataclasses.dataclass
class Evaluation:
    """Greedy success over the fixed starts, after ``episodes`` training episodes."""

    episodes: int
    success_rate: float
    mean_return: float
    mean_steps: float
    wall_seconds: float  # training wall time when it was taken (evaluations excluded)


@dataclasses.dataclass
class TrainResult:
    table: np.ndarray
    returns: np.ndarray      # per finished episode, in order
    success: np.ndarray
    steps: np.ndarray
    evaluations: list[Evaluation]
    wall_seconds: float      # training loop, evaluations and the initial table excluded
    init_seconds: float      # building the initial table
    robot_steps: int         # world-steps simulated and learned from

    @property
    def steps_per_second(self) -> float:
        return self.robot_steps / max(self.wall_seconds, 1e-9)

    def curve(self) -> dict[str, Any]:
        """Learning curve as plain JSON-able lists."""
        return {'return': self.returns.tolist(), 'success': self.success.astype(int).tolist(),
                'steps': self.steps.tolist(),
                'evaluations': [dataclasses.asdict(e) for e in self.evaluations],
                'wall_seconds': self.wall_seconds, 'init_seconds': self.init_seconds,
                'robot_steps': self.robot_steps}


def greedy_policy(problem: Problem, table: np.ndarray, rng: np.random.Generator) -> Policy:
    """Greedy decisions held while the state index stays the same, as in training."""
    held: HeldActions | None = None

    def policy(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        nonlocal held
        if held is None:
            held = HeldActions(len(obs.index), problem.args.gamma)
        held.choose(table, np.flatnonzero(obs.index != held.state), obs.index, 0.0, rng)
        return held.action, problem.actions.angles(held.action, obs)
    return policy


def evaluate(problem: Problem, table: np.ndarray | None, starts: int | None = None,
             seed: int | None = None, record_states: bool = False,
             baseline: Callable[[Problem], Policy] = pulltoy_policy) -> Play:
    """Greedy episodes (the ``baseline`` policy if ``table`` is None) from fixed seeded starts."""
    args = problem.args
    seed = args.eval_seed if seed is None else seed
    start_rng, tie_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    policy = baseline(problem) if table is None else greedy_policy(problem, table, tie_rng)
    return play(problem, policy, starts or args.eval_starts, start_rng, record_states)


def summarize(run: Play, episodes: int, wall: float) -> Evaluation:
    result = run.episodes
    return Evaluation(episodes, float(result.success.mean()), float(result.returns.mean()),
                      float(result.steps.mean()), wall)


def train(args: LearnerArgs, world_config: WorldConfig | None = None,
          table: np.ndarray | None = None, target_success: float | None = None,
          on_progress: Callable[[int, Evaluation | None], None] | None = None) -> TrainResult:
    """
    Train from ``table`` (or the initial table of ``args.init``) for ``args.episodes``.

    With ``target_success`` the run stops at the first evaluation reaching it.
    ``on_progress(episodes, latest_evaluation)`` is called after every step that finished
    episodes.
    """
    compile_kernels()  # a compilation or cache load is not training time
    problem = Problem.from_args(args, world_config)
    rngs = generators(args.seed)
    began = time.perf_counter()
    table = initial_table(problem, rngs.init) if table is None else np.ascontiguousarray(
        table, dtype=np.float64)
    init_seconds = time.perf_counter() - began
    evaluations = [summarize(evaluate(problem, table), 0, 0.0)] if args.eval_every else []
    worlds = TrainingWorlds(problem, table, rngs)
    curves: list = []
    episodes = steps = 0
    next_eval = args.eval_every or None
    wall = 0.0
    reached = target_success is not None and bool(evaluations) and \
        evaluations[-1].success_rate >= target_success
    while episodes < args.episodes and not reached:
        began = time.perf_counter()
        finished = worlds.step(episodes)
        steps += args.num_worlds
        if finished is not None:
            curves.append(finished)
            episodes += len(finished[0])
        wall += time.perf_counter() - began
        if finished is None:
            continue
        latest = None
        if next_eval is not None and (episodes >= next_eval or episodes >= args.episodes):
            latest = summarize(evaluate(problem, worlds.sync_table()), episodes, wall)
            evaluations.append(latest)
            next_eval = (episodes // args.eval_every + 1) * args.eval_every
            reached = target_success is not None and latest.success_rate >= target_success
        if on_progress is not None:
            on_progress(episodes, latest)
    worlds.sync_table()
    if args.eval_every == 0:
        evaluations.append(summarize(evaluate(problem, table), episodes, wall))
    returns, success, lengths = (np.concatenate([c[f] for c in curves])
                                 if curves else np.zeros(0) for f in range(3))
    return TrainResult(table, returns, success.astype(bool), lengths.astype(np.int64),
                       evaluations, wall, init_seconds, steps)


class TrainingWorlds:
    """
    The trainer's N worlds and their decisions, as the arrays of the compiled step.

    ``ints`` and ``floats`` hold one column per world (rows kernels.I_* and F_*): the
    held decision (state, action, discounted reward, gamma**k), the episode (steps,
    return, first-catch memory), the current state index, and the step's lists of due
    worlds and finished episodes.
    """

    def __init__(self, problem: Problem, table: np.ndarray, rngs) -> None:
        args = problem.args
        n = args.num_worlds
        self.problem = problem
        self.table = table
        # The kernels' state-major copy (kernels: Q-learning); written back by sync_table.
        self.values = np.ascontiguousarray(table.T)
        self.rng = rngs.agent
        self.world = World(problem.world, n)
        self.world.reset(rngs.world, problem.scenario)
        self.starts = Starts(problem, self.world, rngs.world, n)
        self.ints = world_rows((kernels.INT_ROWS, n), np.int64)
        self.floats = world_rows((kernels.FLOAT_ROWS, n))
        self.observed = world_rows((kernels.OBSERVED_ROWS, n))  # observe_pass's output
        self.ints[kernels.I_INDEX] = problem.observe(self.world.state).index
        self.ints[kernels.I_HELD_STATE] = -1
        self.sums = np.zeros(table.size)
        self.counts = np.zeros(table.size, dtype=np.int64)
        self.actions = problem.actions.table
        self.learn = np.array([args.alpha, args.gamma, args.gain * args.speed])
        self.ints[kernels.I_DUE] = np.arange(n)
        self._decide(n, args.epsilon(0))

    def step(self, episodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """
        One period of every world, its updates, restarts and new decisions.

        ``episodes`` is the count finished before this step (epsilon's schedule). Returns
        the (returns, success, steps) of the episodes that finished, or None.
        """
        problem = self.problem
        world = self.world
        self.starts.reserve(world.n)
        self.learn[kernels.L_ALPHA] = problem.args.step_size(episodes)
        due, finished, self.starts.cursor = kernels.train_step(
            *world.arrays, self.ints, self.floats, self.observed, self.values, self.sums,
            self.counts, self.starts.pool, self.starts.cursor, problem.space.parameters,
            problem.rewards.parameters, self.actions, self.learn)
        result = None
        if finished:
            episodes += finished
            result = (self.floats[kernels.F_FINISHED_RETURN, :finished].copy(),
                      self.floats[kernels.F_FINISHED_SUCCESS, :finished] != 0,
                      self.ints[kernels.I_FINISHED_STEPS, :finished].copy())
        if due:
            self._decide(due, problem.args.epsilon(episodes))
        return result

    def _decide(self, due: int, epsilon: float) -> None:
        """Take new decisions for the listed due worlds, with select_actions' random numbers."""
        uniforms = self.rng.random(due)
        random_actions = self.rng.integers(0, self.values.shape[1], due)
        kernels.decide(self.values, self.ints, self.floats, due, uniforms, random_actions,
                       float(epsilon))

    def sync_table(self) -> np.ndarray:
        """Write the learned values into the action-major ``table`` and return it."""
        self.table[...] = self.values.T
        return self.table
