"""LearnerArgs.from_mapping: the one road from parameters, flags and records to the config."""

from __future__ import annotations

import dataclasses

from pulltoy_ros.core.actions import ActionKind
from pulltoy_ros.core.args import Init, LearnerArgs, Target, TASK_DEFAULTS
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.tasks import Task
from pulltoy_ros.core.world import Scenario
import pytest


def test_lists_become_tuples_and_other_keys_are_left_out():
    args = LearnerArgs.from_mapping({'ball_edges': [0.2, 0.4], 'alpha': 0.5, 'mode': 'eval',
                                     'table': 'q.npz'})
    assert args.ball_edges == (0.2, 0.4) and args.alpha == 0.5
    assert args.goal_edges == LearnerArgs().goal_edges


def test_a_record_of_every_field_gives_the_args_back():
    args = LearnerArgs.for_task('ball_to_goal', seed=7)
    record = {k: list(v) if isinstance(v, tuple) else v
              for k, v in dataclasses.asdict(args).items()}  # as JSON holds it
    assert LearnerArgs.from_mapping(record) == args


def test_task_defaults_apply_only_when_asked_and_only_to_fields_not_given():
    given = {'task': 'ball_to_goal', 'alpha': 0.1}
    plain = LearnerArgs.from_mapping(given)
    assert plain.alpha == 0.1 and plain.init == LearnerArgs().init
    tasked = LearnerArgs.from_mapping(given, task_defaults=True)
    assert tasked.alpha == 0.1
    assert tasked.init == TASK_DEFAULTS[Task.BALL_TO_GOAL]['init'] != LearnerArgs().init


def test_a_bad_value_is_refused_by_name():
    with pytest.raises(ConfigError, match=r'LearnerArgs\.gamma must be in \[0, 1\], got 2\.0'):
        LearnerArgs.from_mapping({'gamma': 2.0})


def test_the_choice_fields_hold_members_that_equal_their_strings():
    args = LearnerArgs(task='ball_to_goal', actions='even', target='switch', init='zero',
                       scenario='moving_ball')
    assert (args.task, args.actions, args.target, args.init, args.scenario) == (
        Task.BALL_TO_GOAL, ActionKind.EVEN, Target.SWITCH, Init.ZERO, Scenario.MOVING_BALL)
    assert args.task is Task.BALL_TO_GOAL and args.task == 'ball_to_goal'
    assert LearnerArgs().scenario == ''  # the task's own


def test_an_unknown_choice_is_refused_naming_the_choices():
    with pytest.raises(ConfigError, match="unknown action set 'coarse'; choose one of uneven"):
        LearnerArgs(actions='coarse')
