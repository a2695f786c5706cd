"""``pulltoy analyze BAG... --out DIR``: a markdown + JSON + PNG report from bags."""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time

from pulltoy_ros.bag.analysis import analyze_bag
from pulltoy_ros.bag.errors import BagError
from pulltoy_ros.bag.report import write_report
from pulltoy_ros.tools.progress import Progress


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bags', nargs='+', type=Path, help='rosbag2 .mcap files')
    parser.add_argument('--out', type=Path, required=True, help='report folder')


def main(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    runs, errors = [], []
    with Progress(len(args.bags), 'analyze') as bar:
        for path in args.bags:
            try:
                runs.append(analyze_bag(path))
            except BagError as error:
                # One bad bag must not stop the others: report it and go on.
                print(f'pulltoy analyze: {error}', file=sys.stderr)
                errors.append({'path': str(path), 'error': str(error)})
            bar.update(1, path.name)
    try:
        write_report(runs, errors, args.out, list(args.bags))
    except ValueError as error:
        print(f'pulltoy analyze: {error}', file=sys.stderr)
        return 2
    messages = sum(run.message_count for run in runs)
    print(f'{len(runs)} bag(s), {messages} messages in {time.perf_counter() - start:.2f} s; '
          f'report in {args.out / "report.md"}')
    return 1 if errors else 0
