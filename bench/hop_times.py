"""
Where a lockstep step's time goes, hop by hop, in the graph and in its skeleton.

``python -m bench.hop_times [--repeats 5] [--episodes 150] [--rounds 3000]`` runs
``bench_graph``'s skeleton, the 3-process graph and the skeleton with resets (as many steps
an episode as that graph run averaged) in turn, each process timestamping its
message callbacks and publishes (``bench/hop_probe``, loaded through ``PYTHONPATH``), and
prints the medians over the repeats of each run's steady state (from the 300th step to the
50th from the end):

- us a step (all of it, resets included);
- each node's part of the loop: from taking the message that makes it act to the end of
  the publish that passes the loop on (sim: cmd_vel in -> ball/odom out; learner: the
  second of an odometry pair in -> pulltoy/angle out; pulltoy: angle in -> cmd_vel out);
- each transit: from the end of a publish to the start of its callback in the next
  process (DDS, the executor's wake-up, rclpy taking the message);
- the resets: from the learner taking the episode's last state to its next angle out (the
  reset request, the sim's reset and start state, the answer), against one normal step (a
  pair in to the next), and the share of the run they take.

Where the graph's column exceeds the skeleton's is what the nodes add to a step. The
timestamps cost about a microsecond each, in every column.
"""

from __future__ import annotations

import argparse
import bisect
import json
import os
from pathlib import Path
import statistics
import sys
import tempfile
from unittest import mock

from bench.bench_graph import bench_graph, bench_skeleton

PROBE_DIR = Path(__file__).with_name('hop_probe')
ROLES = ('sim', 'learner', 'pulltoy')
WARMUP_STEPS = 300
TAIL_STEPS = 50
# (row, process, topic taken, topic published): each node's part of the loop
PARTS = (('sim: cmd_vel in -> ball/odom out', 'sim', '/cmd_vel', '/ball/odom'),
         ('learner: odometry pair in -> angle out', 'learner', None, '/pulltoy/angle'),
         ('pulltoy: angle in -> cmd_vel out', 'pulltoy', '/pulltoy/angle', '/cmd_vel'))
# (row, publisher, subscriber, topic)
TRANSITS = (('transit robot/odom', 'sim', 'learner', '/robot/odom'),
            ('transit ball/odom', 'sim', 'learner', '/ball/odom'),
            ('transit pulltoy/angle', 'learner', 'pulltoy', '/pulltoy/angle'),
            ('transit cmd_vel', 'pulltoy', 'sim', '/cmd_vel'))


def role_of(argv: list[str]) -> str | None:
    """Return the loop role of a node process (graph or skeleton) from its command line."""
    for role in ROLES:
        if argv[0].endswith(f'{role}_node') or f'--skeleton-role {role}' in ' '.join(argv):
            return role
    return None


def load_events(log_dir: Path) -> dict[str, list[tuple]]:
    """Each role's events ``(start, kind, name, end)``, in start order."""
    events = {}
    for path in log_dir.glob('*.json'):
        logged = json.loads(path.read_text())
        role = role_of(logged['argv'])
        if role:
            events[role] = sorted(tuple(event) for event in logged['events'])
    missing = set(ROLES) - set(events)
    if missing:
        raise RuntimeError(f'no timestamps from {", ".join(sorted(missing))} in {log_dir}')
    return events


def of(events, kind: str, name: str) -> list[tuple]:
    return [event for event in events if event[1] == kind and event[2] == name]


def part_times(takes, publishes) -> list[tuple[float, float]]:
    """(start, seconds) from each callback in ``takes`` to the end of a publish inside it."""
    times = []
    publishes = iter(publishes)
    pub = next(publishes, None)
    for start, _, _, end in takes:
        while pub is not None and pub[0] < start:
            pub = next(publishes, None)
        if pub is not None and pub[0] <= end:
            times.append((start, pub[3] - start))
    return times


def pair_takes(learner) -> list[tuple]:
    """Return the learner's callbacks that complete an odometry pair (either comes first)."""
    takes, pending = [], None
    for event in learner:
        if event[1] == 'in' and event[2] in ('/robot/odom', '/ball/odom'):
            if pending is not None and pending != event[2]:
                takes.append(event)
                pending = None
            else:
                pending = event[2]
    return takes


def transit_times(sender, receiver, topic: str) -> list[tuple[float, float]]:
    """
    (start, seconds) from the end of a publish to the start of the callback it caused.

    The cause is the last publish begun before the callback (not the n-th: a kick of the
    loop published before the match is lost and would shift every pair after it).
    """
    sent = of(sender, 'pub', topic)
    starts = [event[0] for event in sent]
    times = []
    for taken in of(receiver, 'in', topic):
        index = bisect.bisect_left(starts, taken[0])
        if index:
            times.append((taken[0], taken[0] - sent[index - 1][3]))
    return times


def reset_times(learner) -> tuple[list[float], list[float]]:
    """
    Return the resets' and the normal steps' seconds, from the learner's events.

    A reset: from a pair the learner took without answering to its next angle out; the
    start pair taken meanwhile (before the sim's answer) is part of it, not a second one. A
    normal step: from a pair it answered to the next pair.
    """
    takes = pair_takes(learner)
    angles = of(learner, 'pub', '/pulltoy/angle')
    resets, steps = [], []
    index = 0
    ended = -1  # the angle that ended the last reset
    for current, following in zip(takes, takes[1:]):
        while index < len(angles) and angles[index][0] < current[0]:
            index += 1
        if index == len(angles):
            break
        if angles[index][0] <= current[3]:
            steps.append(following[0] - current[0])
        elif index != ended:
            resets.append(angles[index][3] - current[0])
            ended = index
    return resets, steps


def analyse(log_dir: Path) -> dict[str, float]:
    """Return the figures of one run, in microseconds (see the module docstring)."""
    events = load_events(log_dir)
    steps = of(events['sim'], 'in', '/cmd_vel')[WARMUP_STEPS:-TAIL_STEPS]
    first, last = steps[0][0], steps[-1][0]

    def median(times) -> float:
        kept = [seconds for start, seconds in times if first <= start <= last]
        return statistics.median(kept) * 1e6 if kept else float('nan')

    figures = {'us a step': (last - first) / (len(steps) - 1) * 1e6}
    for row, role, taken, published in PARTS:
        takes = pair_takes(events[role]) if role == 'learner' else of(events[role], 'in', taken)
        figures[row] = median(part_times(takes, of(events[role], 'pub', published)))
    for row, sender, receiver, topic in TRANSITS:
        figures[row] = median(transit_times(events[sender], events[receiver], topic))
    figures['loop (parts + transits but robot/odom)'] = sum(
        figures[row] for row, *_ in PARTS + TRANSITS[1:])
    resets, normal = reset_times([e for e in events['learner'] if first <= e[0] <= last])
    figures['normal step: pair in -> next pair in'] = statistics.median(normal) * 1e6
    if resets:
        figures['reset: last pair in -> next angle out'] = statistics.median(resets) * 1e6
        figures['resets, % of the run'] = 100 * sum(resets) / (last - first)
    return figures


def run(kind: str, log_dir: Path, args: argparse.Namespace, seed: int,
        episode_steps: int = 0):
    """
    One run of ``kind`` with every node process timestamping into ``log_dir``.

    Returns the graph's result (None for a skeleton).
    """
    log_dir.mkdir(parents=True)
    path = os.pathsep.join(filter(None, (str(PROBE_DIR), os.environ.get('PYTHONPATH'))))
    # The node processes inherit this environment; it is restored after the run.
    with mock.patch.dict(os.environ, {'PYTHONPATH': path, 'PULLTOY_HOP_LOG': str(log_dir)}):
        if kind == 'graph':
            return bench_graph(args.episodes, composed=False, seed=seed)
        bench_skeleton(args.rounds, episode_steps=episode_steps)
        return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--episodes', type=int, default=150)
    parser.add_argument('--rounds', type=int, default=3000)
    args = parser.parse_args(argv)
    runs: dict[str, list[dict[str, float]]] = {'skeleton': [], 'graph': [], 'resetting': []}
    with tempfile.TemporaryDirectory(prefix='pulltoy_hops_') as tmp:
        for repeat in range(args.repeats):  # interleaved: the columns see the same load
            episode_steps = 0
            for kind in runs:
                log_dir = Path(tmp) / f'{kind}_{repeat}'
                result = run(kind, log_dir, args, repeat, episode_steps)
                if result is not None:
                    episode_steps = round(result.steps / len(result.episodes))
                runs[kind].append(analyse(log_dir))
    print(f'medians of {args.repeats} interleaved runs (us, steady state)')
    print(f'{"":42s} {"skeleton":>9s} {"graph":>9s} {"+resets":>9s} {"graph - skeleton":>17s}'
          f' {"graph - +resets":>16s}')
    for row in runs['graph'][0]:
        values = [statistics.median(run[row] for run in runs[kind] if row in run)
                  if any(row in run for run in runs[kind]) else None for kind in runs]
        skeleton, graph, resetting = values
        shown = ' '.join(f'{v:9.1f}' if v is not None else f'{"":9s}' for v in values)
        differences = ' '.join(f'{graph - floor:+{width}.1f}' if floor is not None
                               else ' ' * width
                               for floor, width in ((skeleton, 17), (resetting, 16)))
        print(f'{row:42s} {shown} {differences}')
    for floor, name in (('skeleton', 'skeleton'), ('resetting', 'skeleton with resets')):
        ratios = [bare['us a step'] / graph['us a step']
                  for bare, graph in zip(runs[floor], runs['graph'])]
        print(f'graph / {name} steps/s: median {statistics.median(ratios):.2f} '
              f"(per run {', '.join(f'{ratio:.2f}' for ratio in ratios)})")
    return 0


if __name__ == '__main__':
    sys.exit(main())
