"""
What each action set and initial table learns on every task, at the learning report's budget.

Run: ``.venv/bin/python -m bench.bench_learning [--seeds 3] [--quick]``. Trains every task x
{uneven, even, fine} x {zero, Pulltoy-seeded} (the convergence runs of ``pulltoy
learn-report``: 4096 worlds, alpha 0.1, epsilon 0.3 -> 0.02 over half the episodes, greedy
success on 512 fixed starts every 1/16 of the budget) with seeds 1..``--seeds`` and prints,
per configuration, medians over the seeds of the greedy success before training, the best
and the final one, and the episodes and wall time (initial table + training) to the task's
threshold (with the values of every seed: the seed moves them more than the machine does),
then the seeded / zero ratio of the median episodes to threshold.
"""

from __future__ import annotations

import argparse
import statistics

from pulltoy_ros.core.tasks import Task
from pulltoy_ros.tools.learn_report import ACTION_SETS, Budget, convergence, INITS, THRESHOLDS
from pulltoy_ros.tools.progress import Progress


def median_or_none(values):
    """Median of the values, or None unless every seed reached the threshold."""
    return None if None in values else statistics.median(values)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--seeds', type=int, default=3)
    parser.add_argument('--quick', action='store_true', help='the quick report budget')
    args = parser.parse_args()
    budget = Budget.make(args.quick)
    seeds = range(1, args.seeds + 1)
    runs = len(Task) * len(ACTION_SETS) * len(INITS) * len(seeds)
    with Progress(runs, 'bench_learning') as progress:
        by_seed = [convergence(budget, progress, seed)[0] for seed in seeds]
    print(f'greedy success on {budget.eval_starts} fixed starts, {budget.num_worlds} worlds, '
          f'medians over seeds {seeds.start}..{seeds.stop - 1}')
    print(f"{'task':12s} {'episodes':>8s}  {'actions/init':15s} {'start':>6s} {'best':>6s} "
          f"{'final':>6s}  to threshold: median episodes, wall s [every seed's episodes]")
    for task in by_seed[0]:
        to_threshold = {}
        for name in by_seed[0][task]:
            runs_of = [results[task][name] for results in by_seed]
            successes = [[e['success_rate'] for e in run['evaluations']] for run in runs_of]
            episodes = [run['to_threshold']['episodes'] for run in runs_of]
            walls = [run['to_threshold']['wall_seconds'] for run in runs_of]
            to_threshold[name] = median_or_none(episodes)
            reached = ('not reached by every seed' if to_threshold[name] is None else
                       f'{to_threshold[name]:.0f} ep, {median_or_none(walls):.2f} s')
            every = ', '.join('-' if e is None else str(e) for e in episodes)
            print(f'{task:12s} {budget.episodes[task]:8d}  {name:15s} '
                  f'{statistics.median(s[0] for s in successes):6.3f} '
                  f'{statistics.median(max(s) for s in successes):6.3f} '
                  f'{statistics.median(s[-1] for s in successes):6.3f}  '
                  f'{reached} [{every}] (>= {THRESHOLDS[task]})')
        ratios = []
        for actions in ACTION_SETS:
            seeded, zero = to_threshold[f'{actions}/pulltoy'], to_threshold[f'{actions}/zero']
            if seeded is None or zero is None:
                ratio = '-'
            elif zero == 0:
                ratio = 'both at it before training' if seeded == 0 else '-'
            else:
                ratio = f'{seeded / zero:.2f}'
            ratios.append(f'{actions} {ratio}')
        print(f'{task:12s} seeded/zero median episodes to threshold: {", ".join(ratios)}')


if __name__ == '__main__':
    main()
