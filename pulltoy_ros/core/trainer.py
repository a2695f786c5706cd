"""
Vectorized Q-learning over ``num_worlds`` worlds with autoreset (the ``pulltoy train`` core).

Every step: one Pulltoy period under each world's held action, rewards, the batched
eq. (1.3) update for the worlds whose decision ended (new state index or episode end, see
:mod:`pulltoy_ros.core.qlearning`), restart of the finished worlds from the task's
scenario, then new epsilon-greedy decisions (epsilon by episodes completed) for them.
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

from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.discretize import Observation
from pulltoy_ros.core.episodes import Batch, Play, play, Policy, Problem, pulltoy_policy
from pulltoy_ros.core.qlearning import generators, HeldActions, initial_table
from pulltoy_ros.core.world import WorldConfig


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
        return held.action, problem.actions.angles(held.action, obs.ball_angle)
    return policy


def evaluate(problem: Problem, table: np.ndarray | None, starts: int | None = None,
             seed: int | None = None, record_states: bool = False) -> Play:
    """Greedy episodes (Pulltoy if ``table`` is None) from fixed seeded starts."""
    args = problem.args
    seed = args.eval_seed if seed is None else seed
    start_rng, tie_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    policy = pulltoy_policy(problem) if table is None else greedy_policy(problem, table, tie_rng)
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
    problem = Problem.from_args(args, world_config)
    rngs = generators(args.seed)
    began = time.perf_counter()
    table = initial_table(problem, rngs.init) if table is None else table
    init_seconds = time.perf_counter() - began
    evaluations = [summarize(evaluate(problem, table), 0, 0.0)] if args.eval_every else []
    batch = Batch(problem, args.num_worlds, rngs.world)
    held = HeldActions(args.num_worlds, args.gamma)
    held.choose(table, np.arange(args.num_worlds), batch.obs.index, args.epsilon(0), rngs.agent)
    scratch = np.empty(table.size, dtype=np.intp)
    curves: list = []
    episodes = steps = 0
    next_eval = args.eval_every or None
    wall = 0.0
    reached = target_success is not None and bool(evaluations) and \
        evaluations[-1].success_rate >= target_success
    while episodes < args.episodes and not reached:
        began = time.perf_counter()
        transition = batch.step(*problem.action_wheels(held.action, batch.obs))
        held.collect(transition.reward)
        due = held.due(batch.obs.index, transition.done)
        held.learn(table, due, batch.obs.index, transition.terminated, args.alpha, scratch)
        steps += args.num_worlds
        finished = None
        if transition.done.any():
            finished = batch.restart(transition)
            curves.append(finished)
            episodes += len(finished.returns)
        held.choose(table, due, batch.obs.index, args.epsilon(episodes), rngs.agent)
        wall += time.perf_counter() - began
        if finished is None:
            continue
        latest = None
        if next_eval is not None and (episodes >= next_eval or episodes >= args.episodes):
            latest = summarize(evaluate(problem, table), episodes, wall)
            evaluations.append(latest)
            next_eval = (episodes // args.eval_every + 1) * args.eval_every
            reached = target_success is not None and latest.success_rate >= target_success
        if on_progress is not None:
            on_progress(episodes, latest)
    if args.eval_every == 0:
        evaluations.append(summarize(evaluate(problem, table), episodes, wall))
    returns, success, lengths = (np.concatenate([getattr(c, f) for c in curves])
                                 if curves else np.zeros(0)
                                 for f in ('returns', 'success', 'steps'))
    return TrainResult(table, returns, success.astype(bool), lengths.astype(np.int64),
                       evaluations, wall, init_seconds, steps)
