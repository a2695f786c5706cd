"""
Run every benchmark script, one after the other, and collect their output.

Run: ``make bench`` (or ``.venv/bin/python -m bench.run_all [--out out/bench]``). Each
script runs in its own process so that none inherits another's warm caches or DDS
participants; ``results.md`` in ``--out`` holds the machine, the date and every script's
output, from which BENCHMARKS.md is written.
"""

from __future__ import annotations

import argparse
import datetime
import os
from pathlib import Path
import platform
import subprocess
import sys
import time

SCRIPTS = ('bench_core', 'bench_trainer', 'bench_envs', 'bench_learning', 'bench_graph',
           'hop_times', 'bench_bags', 'bench_view', 'profile_paths')


def machine() -> str:
    model = 'unknown CPU'
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                model = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return (f'{model}, {os.cpu_count()} cores, Python {platform.python_version()}, '
            f'{platform.platform()}')


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--out', type=Path, default=Path('out/bench'))
    parser.add_argument('--only', nargs='+', choices=SCRIPTS, default=list(SCRIPTS))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    sections = [f'# Benchmark run {datetime.datetime.now().isoformat(timespec="seconds")}',
                '', f'Machine: {machine()}', '']
    failed = []
    for name in args.only:
        print(f'== {name}', flush=True)
        began = time.perf_counter()
        run = subprocess.run([sys.executable, '-m', f'bench.{name}'], capture_output=True,
                             text=True)
        print(run.stdout, end='', flush=True)
        if run.returncode:
            failed.append(name)
            print(run.stderr[-4000:], file=sys.stderr)
        (args.out / f'{name}.txt').write_text(run.stdout + run.stderr)
        sections += [f'## {name} ({time.perf_counter() - began:.0f} s, exit {run.returncode})',
                     '', '```', run.stdout.rstrip(), '```', '']
    (args.out / 'results.md').write_text('\n'.join(sections))
    print(f'results: {args.out / "results.md"}')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
