"""
``pulltoy train``: vectorized Q-learning; writes the Q-table and its learning curve.

Every :class:`~pulltoy_ros.core.args.LearnerArgs` field is a flag (``--epsilon-start``).
The table goes to ``--out`` (``.npz``), the curve (per-episode return, success, steps and
the greedy evaluations) to the same name with ``.curve.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
import typing
from typing import Callable

from pulltoy_ros.core.actions import ActionKind
from pulltoy_ros.core.args import Init, LearnerArgs, Target, TASK_DEFAULTS
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.files import write_text
from pulltoy_ros.core.qtable import save_table
from pulltoy_ros.core.robots import robot_config
from pulltoy_ros.core.tasks import Task
from pulltoy_ros.core.trainer import Evaluation, train, TrainResult
from pulltoy_ros.core.world import Scenario
from pulltoy_ros.tools.argtypes import Number, OutputFile
from pulltoy_ros.tools.progress import Progress
from pulltoy_ros.tools.robot_args import add_robot_argument

CHOICES = {'task': tuple(t.value for t in Task), 'actions': tuple(k.value for k in ActionKind),
           'init': tuple(i.value for i in Init), 'target': tuple(t.value for t in Target),
           'scenario': ('',) + tuple(s.value for s in Scenario if s is not Scenario.GIVEN)}


def default_text(name: str, default) -> str:
    """Return the default of a field, and the tasks' own where they differ (TASK_DEFAULTS)."""
    own = [f'{task.value}: {values[name]}' for task, values in TASK_DEFAULTS.items()
           if name in values]
    return f' (default: {default}' + ''.join(f'; {o}' for o in own) + ')'


def add_learner_arguments(parser: argparse.ArgumentParser) -> None:
    """
    One ``--flag`` per LearnerArgs field, with its default and help text.

    A flag not given is left out of the namespace, so that the task's defaults
    (:meth:`LearnerArgs.for_task`) apply.
    """
    hints = typing.get_type_hints(LearnerArgs)
    for field in dataclasses.fields(LearnerArgs):
        flag = '--' + field.name.replace('_', '-')
        hint = hints[field.name]
        default = list(field.default) if isinstance(field.default, tuple) else field.default
        help_text = field.metadata.get('help', '') + default_text(field.name, default)
        if typing.get_origin(hint) is tuple:
            parser.add_argument(flag, type=float, nargs='+', default=argparse.SUPPRESS,
                                help=help_text)
        else:
            # A choice flag stays a string: argparse names the choices of a bad one.
            kind = str if field.name in CHOICES else hint
            parser.add_argument(flag, type=kind, default=argparse.SUPPRESS, help=help_text,
                                choices=CHOICES.get(field.name))


def learner_args(namespace: argparse.Namespace) -> LearnerArgs:
    """Return the LearnerArgs of the flags given, on the defaults of ``--task``."""
    return LearnerArgs.from_mapping(vars(namespace), task_defaults=True)


def curve_path(table_path: Path) -> Path:
    return table_path.with_suffix('.curve.json')


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    add_learner_arguments(parser)
    parser.add_argument('--out', type=OutputFile(), default=Path('q.npz'),
                        help='Q-table file to write (default: %(default)s)')
    parser.add_argument('--target-success', type=Number(float, 0, 1), default=None,
                        help='stop at the first greedy evaluation reaching this success rate')


def check(args: argparse.Namespace) -> None:
    """Apply the LearnerArgs rules and ask for something to train; raises ConfigError."""
    episodes = learner_args(args).episodes
    if episodes < 1:
        raise ConfigError(f'--episodes must be >= 1 (0 would write an untrained table), got '
                          f'{episodes}')


def run(config: LearnerArgs, args: argparse.Namespace,
        on_progress: Callable[[int, Evaluation | None], None] | None = None) -> TrainResult:
    """Train ``config`` with the other options in ``args``: ``pulltoy train``, a sweep run."""
    return train(config, robot_config(args.robot), target_success=args.target_success,
                 on_progress=on_progress)


def main(args: argparse.Namespace) -> int:
    config = learner_args(args)
    with Progress(config.episodes, f'train {config.task}/{config.actions}/{config.init}') as bar:
        def on_progress(episodes, evaluation):
            extra = '' if evaluation is None else f'greedy success {evaluation.success_rate:.3f}'
            bar.update(episodes - bar.done, extra)
        result = run(config, args, on_progress)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    episodes = len(result.returns)
    save_table(args.out, result.table, config, args.robot, episodes=episodes)
    curve = curve_path(args.out)
    write_text(curve, json.dumps({'robot': args.robot, 'args': dataclasses.asdict(config),
                                  **result.curve()}))
    final = result.evaluations[-1]
    print(f'robot {args.robot}: {episodes} episodes, {result.robot_steps} robot-steps in '
          f'{result.wall_seconds:.2f} s '
          f'({result.steps_per_second / 1e6:.2f} M steps/s; initial table '
          f'{result.init_seconds:.2f} s); greedy success {final.success_rate:.3f} over '
          f'{config.eval_starts} fixed starts')
    print(f'wrote {args.out} and {curve}')
    return 0
