"""
Trainer throughput and time-to-learn of the ``ball`` task (issue 3 targets).

Run: ``.venv/bin/python -m bench.bench_trainer [--repeats 3] [--quick]``. Prints medians
over repeats of:

- trainer robot-steps/s (every world-step, the Q update and autoreset included; the
  initial table and the greedy evaluations excluded) at N = 64, 4096, 65536, next to a
  bare numpy baseline at the same N (one unicycle kinematic step plus one naive
  fancy-index Q update: the least any tabular trainer must do), as the median of the
  ratios of interleaved pairs (baseline, trainer), each timed run lasting about a second:
  shorter runs moved the ratio by 30 % between runs here;
- wall time (initial table + training, evaluations excluded) and episodes until the
  greedy policy reaches >= 95 % success on the fixed evaluation starts, Pulltoy-seeded vs
  zero init, for the uneven and even action sets (seeds 1..repeats).

Targets: >= 3 M robot-steps/s at N = 4096; ``ball`` learned in <= 5 s; seeded init needing
<= 1/5 of the episodes of zero init.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.trainer import train

# N -> episodes of one timed trainer run; the baseline times BASELINE_ROBOT_STEPS
BATCHES = {64: 30000, 4096: 200000, 65536: 262144}
BASELINE_ROBOT_STEPS = 6_000_000
TARGET_STEPS_PER_SECOND = 3e6
TARGET_SUCCESS = 0.95
TARGET_WALL = 5.0


def baseline_steps_per_second(n: int, steps: int | None = None) -> float:
    """Bare numpy: one kinematic step and one Q update (naive fancy indexing) per period."""
    steps = steps or max(300, BASELINE_ROBOT_STEPS // n)
    rng = np.random.default_rng(0)
    x, y, yaw = rng.random((3, n))
    linear, angular = rng.random((2, n))
    table = np.zeros((8, 11520))
    states, next_states = rng.integers(0, 11520, (2, n))
    actions = rng.integers(0, 8, n)
    rewards = rng.random(n)
    dt = 0.025
    began = time.perf_counter()
    for _ in range(steps):
        x += linear * np.cos(yaw) * dt
        y += linear * np.sin(yaw) * dt
        yaw += angular * dt
        target = rewards + 0.98 * table[:, next_states].max(axis=0)
        table[actions, states] += 0.1 * (target - table[actions, states])
    return n * steps / (time.perf_counter() - began)


def trainer_steps_per_second(n: int, episodes: int, seed: int) -> float:
    args = LearnerArgs(task='ball', actions='uneven', init='zero', num_worlds=n,
                       episodes=episodes, eval_every=0, eval_starts=64, seed=seed)
    return train(args).steps_per_second


def time_to_learn(actions: str, init: str, seed: int, max_episodes: int) -> tuple:
    """(wall s, episodes) to the first greedy evaluation >= TARGET_SUCCESS, or (None, None)."""
    args = LearnerArgs(task='ball', actions=actions, init=init, seed=seed,
                       episodes=max_episodes, eval_every=1000,
                       epsilon_decay_episodes=max_episodes // 2)
    result = train(args, target_success=TARGET_SUCCESS)
    for evaluation in result.evaluations:
        if evaluation.success_rate >= TARGET_SUCCESS:
            return evaluation.wall_seconds + result.init_seconds, evaluation.episodes
    return None, None


def median_or_none(values):
    present = [v for v in values if v is not None]
    return statistics.median(present) if len(present) == len(values) else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--repeats', type=int, default=3)
    parser.add_argument('--quick', action='store_true', help='N = 4096 only, fewer episodes')
    args = parser.parse_args()
    batches = {4096: BATCHES[4096] // 2} if args.quick else BATCHES
    print('trainer robot-steps/s (ball, uneven), medians of', args.repeats,
          'interleaved pairs (bare, trainer)')
    print(f"{'N':>6}  {'trainer':>10}  {'bare numpy':>10}  ratio  (per pair)")
    for n, episodes in batches.items():
        pairs = [(baseline_steps_per_second(n), trainer_steps_per_second(n, episodes, seed))
                 for seed in range(1, args.repeats + 1)]
        ratios = [t / b for b, t in pairs]
        trainer = statistics.median(t for _, t in pairs)
        bare = statistics.median(b for b, _ in pairs)
        print(f'{n:6d}  {trainer / 1e6:8.2f} M  {bare / 1e6:8.2f} M  '
              f'{statistics.median(ratios):5.2f}  ({", ".join(f"{r:.2f}" for r in ratios)})')
        if n == 4096:
            verdict = 'met' if trainer >= TARGET_STEPS_PER_SECOND else 'NOT met'
            print(f'target {TARGET_STEPS_PER_SECOND / 1e6:g} M robot-steps/s at N = 4096: '
                  f'{verdict}')
    max_episodes = 60000 if args.quick else 200000
    print(f'\nball task: wall s and episodes to >= {TARGET_SUCCESS:.0%} greedy success '
          f'(median of {args.repeats} seeds; "-" = not within {max_episodes} episodes)')
    for actions in ('uneven', 'even'):
        results = {}
        for init in ('pulltoy', 'zero'):
            runs = [time_to_learn(actions, init, seed, max_episodes)
                    for seed in range(1, args.repeats + 1)]
            results[init] = (median_or_none([r[0] for r in runs]),
                             median_or_none([r[1] for r in runs]))
            wall, episodes = results[init]
            print(f'  {actions:6s} {init:7s}  wall '
                  f"{'-' if wall is None else f'{wall:.2f} s':>8}  episodes "
                  f"{'-' if episodes is None else episodes}")
        seeded, zero = results['pulltoy'][1], results['zero'][1]
        if seeded is not None and zero:
            print(f'  {actions}: seeded/zero episodes = {seeded / zero:.3f} (target <= 0.2)')
        elif seeded is not None and zero == 0:
            print(f'  {actions}: zero init is already at the threshold before training')
        elif seeded is not None:
            print(f'  {actions}: zero init did not reach the threshold within {max_episodes} '
                  'episodes')


if __name__ == '__main__':
    main()
