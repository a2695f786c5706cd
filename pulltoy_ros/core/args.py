"""
``LearnerArgs``: the one configuration of the Q-learner (cleanrl ``Args`` style).

The trainer, ``pulltoy train`` (one ``--flag`` per field), the sweeps' records and the
learner node's parameters all map onto it through :meth:`LearnerArgs.from_mapping`;
``field.metadata['help']`` is each field's help text.

The choice fields (task, actions, target, init, scenario) hold members of their enums;
``__post_init__`` turns the strings they are given into them. The enums are ``StrEnum``s:
a member equals its string and ``json.dumps`` writes that string, so the sweeps' run ids,
their records and the Q-table metadata read as they did when the fields were strings.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import Any, Mapping

from pulltoy_ros.core.actions import ActionKind
from pulltoy_ros.core.discretize import check_edges
from pulltoy_ros.core.errors import ConfigError, parse_choice
from pulltoy_ros.core.tasks import Task
from pulltoy_ros.core.world import Scenario


def option(default, help_text: str):
    """Declare a field with its ``--help`` text (read by ``pulltoy train`` and the node)."""
    return dataclasses.field(default=default, metadata={'help': help_text})


class Target(enum.StrEnum):
    """What the ``uneven`` offsets are measured from (actions module docstring)."""

    BALL = 'ball'
    SWITCH = 'switch'          # the ball, then the opponent goal once the ball is caught

    @classmethod
    def parse(cls, name: str) -> Target:
        return parse_choice(cls, name, 'target')


class Init(enum.StrEnum):
    """Initial Q-values: all zero, or seeded from rollouts of a hand-made controller."""

    ZERO = 'zero'
    PULLTOY = 'pulltoy'        # Pulltoy to the ball
    SWITCHING = 'switching'    # Pulltoy to the ball, then to the goal once caught

    @classmethod
    def parse(cls, name: str) -> Init:
        return parse_choice(cls, name, 'init')


@dataclasses.dataclass(frozen=True)
class LearnerArgs:
    """Hyper-parameters and problem definition of one Q-learning run."""

    task: Task = option(Task.BALL, 'task: ball, ball_to_goal, offense or defense')
    actions: ActionKind = option(ActionKind.UNEVEN, 'action set: uneven, even or fine')
    target: Target = option(Target.BALL, 'what the uneven offsets follow: ball, or switch (the '
                            'ball, then the goal once the ball is caught)')
    init: Init = option(Init.PULLTOY, 'initial Q-values: zero, pulltoy (Pulltoy rollouts) or '
                        'switching (rollouts of Pulltoy to the ball, then to the goal)')
    scenario: Scenario | str = option('', 'episode starts (random, moving_ball, defense); '
                                      "empty: the task's own")
    alpha: float = option(0.2, 'step size of eq. (1.3) at the first episode')
    alpha_end: float = option(0.2, 'step size after alpha_decay_episodes')
    alpha_decay_episodes: int = option(0, 'episodes of the linear step-size decay (0: alpha '
                                       'throughout)')
    gamma: float = option(0.98, 'discount per control period (0.98: half-life 0.9 s at 40 Hz)')
    epsilon_start: float = option(0.3, 'exploration probability at the first episode')
    epsilon_end: float = option(0.02, 'exploration probability after epsilon_decay_episodes')
    epsilon_decay_episodes: int = option(20000, 'episodes of the linear epsilon decay')
    episodes: int = option(40000, 'episodes to train (all worlds together)')
    seed: int = option(1, 'seed of every random generator of the run')
    num_worlds: int = option(4096, 'worlds simulated together by the trainer')
    speed: float = option(1.0, 'V_c of the Pulltoy law (m/s)')
    gain: float = option(1.0, 'A of the Pulltoy law')
    ball_edges: tuple[float, ...] = option((0.1, 0.3, 0.6), 'ball distance bin edges (m)')
    goal_edges: tuple[float, ...] = option((0.3, 0.6, 1.0), 'goal distance bin edges (m)')
    still_speed: float = option(0.05, 'ball speed (m/s) below which it counts as still')
    goal_reach: float = option(0.2, 'd_g (m) below which the robot is near the goal (reward 2)')
    init_episodes: int = option(4096, 'Pulltoy rollouts (episodes) used to seed the table')
    init_gap: float = option(0.5, 'other actions start at (1 - init_gap) x the Pulltoy value')
    eval_every: int = option(4000, 'episodes between greedy evaluations (0: only at the end)')
    eval_starts: int = option(512, 'fixed starts of a greedy evaluation')
    eval_seed: int = option(12345, 'seed of the fixed evaluation starts')

    def __post_init__(self):
        choices = {'task': Task.parse(self.task), 'actions': ActionKind.parse(self.actions),
                   'target': Target.parse(self.target), 'init': Init.parse(self.init),
                   'scenario': Scenario.parse(self.scenario) if self.scenario else ''}
        for name, member in choices.items():
            object.__setattr__(self, name, member)
        object.__setattr__(self, 'ball_edges', check_edges('ball_edges', self.ball_edges))
        object.__setattr__(self, 'goal_edges', check_edges('goal_edges', self.goal_edges))
        for name in ('alpha', 'alpha_end', 'gamma', 'epsilon_start', 'epsilon_end', 'init_gap'):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0 <= value <= 1):
                raise ConfigError(f'LearnerArgs.{name} must be in [0, 1], got {value!r}')
        for name in ('speed', 'gain', 'still_speed', 'goal_reach'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f'LearnerArgs.{name} must be finite and > 0, got {value!r}')
        for name in ('num_worlds', 'init_episodes', 'eval_starts'):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f'LearnerArgs.{name} must be >= 1, got {getattr(self, name)}')
        for name in ('episodes', 'epsilon_decay_episodes', 'alpha_decay_episodes', 'eval_every',
                     'seed', 'eval_seed'):
            if int(getattr(self, name)) < 0:
                raise ConfigError(f'LearnerArgs.{name} must be >= 0, got {getattr(self, name)}')

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], task_defaults: bool = False
                     ) -> LearnerArgs:
        """
        Return the LearnerArgs of the fields in ``values``; ConfigError on a bad value.

        ``values`` is a node's parameter values, parsed ``pulltoy train`` flags or a JSON
        record: keys that are not fields are left out, lists become tuples. A field not in
        ``values`` takes its plain default or, with ``task_defaults``, the default of its
        task (:meth:`for_task`, as ``pulltoy train --task`` does).
        """
        given = {field.name: values[field.name] for field in dataclasses.fields(cls)
                 if field.name in values}
        given.update({name: tuple(given[name]) for name in TUPLE_FIELDS if name in given})
        return cls.for_task(**given) if task_defaults else cls(**given)

    @classmethod
    def for_task(cls, task: Task | str = Task.BALL, **given) -> LearnerArgs:
        """Return ``task`` at its defaults (TASK_DEFAULTS) with the ``given`` fields on top."""
        return cls(task=task, **{**TASK_DEFAULTS.get(Task.parse(task), {}), **given})

    def epsilon(self, episode: int) -> float:
        """Linear schedule (cleanrl ``linear_schedule``) by episodes completed."""
        return linear_schedule(self.epsilon_start, self.epsilon_end,
                               self.epsilon_decay_episodes, episode)

    def step_size(self, episode: int) -> float:
        """Alpha after ``episode`` episodes: linear from alpha to alpha_end, if it decays."""
        if self.alpha_decay_episodes == 0:
            return self.alpha
        return linear_schedule(self.alpha, self.alpha_end, self.alpha_decay_episodes, episode)


TUPLE_FIELDS = tuple(field.name for field in dataclasses.fields(LearnerArgs)
                     if isinstance(field.default, tuple))


def linear_schedule(start: float, end: float, duration: int, episode: int) -> float:
    """From ``start`` at episode 0 to ``end`` at ``duration`` episodes, then ``end``."""
    if duration == 0:
        return end
    fraction = min(episode / duration, 1.0)
    return start + fraction * (end - start)


# Defaults that differ by task (``pulltoy train --task T`` and LearnerArgs.for_task); the
# measurements behind them are in docs/learning.md ("Ball-To-Goal").
TASK_DEFAULTS: dict[Task, dict] = {
    Task.BALL_TO_GOAL: {'target': Target.SWITCH, 'init': Init.SWITCHING,
                        'alpha': 0.02, 'epsilon_start': 0.05, 'epsilon_end': 0.05,
                        'episodes': 40000, 'eval_every': 10000, 'eval_starts': 1000},
}
