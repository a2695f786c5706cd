"""
What each action set and initial table learns on every task, at the learning report's budget.

Run: ``.venv/bin/python -m bench.bench_learning [--quick]``. Trains every task x {uneven,
even, fine} x {zero, Pulltoy-seeded} (the convergence runs of ``pulltoy learn-report``:
4096 worlds, alpha 0.1, epsilon 0.3 -> 0.02 over half the episodes, greedy success on 512
fixed starts every 1/16 of the budget) and prints, per run, the greedy success before
training, the best and the final one, and the episodes and wall time (initial table +
training) to the task's threshold.
"""

from __future__ import annotations

import argparse

from pulltoy_ros.core.tasks import Task
from pulltoy_ros.tools.learn_report import ACTION_SETS, Budget, convergence, INITS, THRESHOLDS
from pulltoy_ros.tools.progress import Progress


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='the quick report budget')
    args = parser.parse_args()
    budget = Budget.make(args.quick)
    with Progress(len(Task) * len(ACTION_SETS) * len(INITS), 'bench_learning') as progress:
        results, _ = convergence(budget, progress)
    print(f'greedy success on {budget.eval_starts} fixed starts, {budget.num_worlds} worlds')
    print(f"{'task':12s} {'episodes':>8s}  {'actions/init':15s} {'start':>6s} {'best':>6s} "
          f"{'final':>6s}  {'to threshold':>22s}")
    for task, runs in results.items():
        for name, run in runs.items():
            successes = [e['success_rate'] for e in run['evaluations']]
            crossing = run['to_threshold']
            reached = ('not reached' if crossing['episodes'] is None else
                       f"{crossing['episodes']} ep, {crossing['wall_seconds']:.2f} s")
            print(f'{task:12s} {budget.episodes[task]:8d}  {name:15s} {successes[0]:6.3f} '
                  f'{max(successes):6.3f} {successes[-1]:6.3f}  '
                  f'{reached:>22s} (>= {THRESHOLDS[task]})')


if __name__ == '__main__':
    main()
