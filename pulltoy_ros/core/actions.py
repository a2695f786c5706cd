"""
Action sets: an action is the angle phi_f fed to the Pulltoy law (eq. 1.2).

==========  =======  ==================================================================
name        actions  offsets (deg)
==========  =======  ==================================================================
uneven      8        0, +10, -10, +30, -30, +75, -75, 180, added to the ball bearing
                     (Fig. 1.3b: dense around the target, coarse elsewhere); action 0
                     is plain Pulltoy to the ball.
even        8        0, 45, ..., 315 relative to the heading (Fig. 1.3a).
fine        32       0, 11.25, ..., 348.75 relative to the heading: the "finely divided"
                     reference with four times the actions.
==========  =======  ==================================================================

Positive angles are to the robot's left (REP 103). "The Pulltoy action" of a state is the
one that heads for the ball: offset 0 for ``uneven``, the action nearest the ball
bearing for ``even`` / ``fine``.

Targets of ``uneven`` (``LearnerArgs.target``): ``ball``, the offsets are from the ball
bearing; ``switch``, from the ball bearing until the ball is closer to the front edge
than ``switch`` (the catch distance), then from the opponent goal's bearing: the paper's
"target" of Ball-To-Goal, To-Ball then To-Goal, so the set is dense around the ball
before the catch and around the goal after it, and offset 0 is the hand-made switching
controller (:func:`pulltoy_ros.core.episodes.switching_policy`).
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.errors import parse_choice
from pulltoy_ros.core.geometry import wrap_angle


class ActionKind(enum.StrEnum):
    """Names of the action sets."""

    UNEVEN = 'uneven'
    EVEN = 'even'
    FINE = 'fine'

    @classmethod
    def parse(cls, name: str) -> ActionKind:
        return parse_choice(cls, name, 'action set')


UNEVEN_OFFSETS_DEG = (0.0, 10.0, -10.0, 30.0, -30.0, 75.0, -75.0, 180.0)
FINE_ACTIONS = 32


@dataclasses.dataclass(frozen=True)
class ActionSet:
    """Offsets (rad) of one action set, relative to the ball bearing or to the heading."""

    kind: ActionKind
    offsets: np.ndarray
    relative_to_ball: bool
    switch: float = 0.0  # m: offsets from the goal bearing once d_b < switch (0: never)

    @classmethod
    def make(cls, kind: ActionKind | str, switch: float = 0.0) -> ActionSet:
        """Return the set ``kind``; ``switch`` > 0 makes ``uneven`` follow the To-Goal target."""
        kind = ActionKind.parse(kind)
        if kind is ActionKind.UNEVEN:
            return cls(kind, np.radians(UNEVEN_OFFSETS_DEG), True, switch)
        count = len(UNEVEN_OFFSETS_DEG) if kind is ActionKind.EVEN else FINE_ACTIONS
        return cls(kind, wrap_angle(np.arange(count) * (2.0 * math.pi / count)), False)

    @property
    def size(self) -> int:
        return len(self.offsets)

    @functools.cached_property
    def table(self) -> np.ndarray:
        """
        Return the (A, 5) rows the kernels map actions by (columns kernels.A_*).

        Columns: the reference, the cos and sin of the offset, the switch distance and
        the offset itself.

        The reference (kernels.REFERENCE_*) is the ball bearing for ``uneven``, the
        heading for ``even`` and ``fine``; a new action set (e.g. offsets from the goal
        bearing, kernels.REFERENCE_GOAL) is new rows, not new kernel code.
        """
        rows = np.zeros((self.size, kernels.ACTION_COLUMNS))
        if not self.relative_to_ball:
            rows[:, kernels.A_REFERENCE] = kernels.REFERENCE_HEADING
        elif self.switch > 0:
            rows[:, kernels.A_REFERENCE] = kernels.REFERENCE_TARGET
            rows[:, kernels.A_SWITCH] = self.switch
        else:
            rows[:, kernels.A_REFERENCE] = kernels.REFERENCE_BALL
        directions = np.empty((2, self.size))
        kernels.unit_vectors(np.ascontiguousarray(self.offsets, dtype=float), directions)
        rows[:, kernels.A_COS], rows[:, kernels.A_SIN] = directions
        rows[:, kernels.A_OFFSET] = self.offsets
        return rows

    def references(self, obs) -> np.ndarray | float:
        """Bearing (rad) each world's offsets are measured from, given its ``Observation``."""
        if not self.relative_to_ball:
            return 0.0
        if self.switch > 0:
            return np.where(obs.ball_distance < self.switch, obs.goal_angle, obs.ball_angle)
        return obs.ball_angle

    def angles(self, actions: np.ndarray, obs) -> np.ndarray:
        """phi_f (rad, (-pi, pi]) of each action, given the worlds' ``Observation``."""
        if self.relative_to_ball:
            return wrap_angle(self.references(obs) + self.offsets[actions])
        return self.offsets[actions]

    def nearest(self, angle: np.ndarray, obs) -> np.ndarray:
        """Return the action whose phi_f is nearest to ``angle`` (rad) in each world."""
        relative = wrap_angle(np.asarray(angle) - self.references(obs))
        gaps = np.abs(wrap_angle(self.offsets[:, None] - np.atleast_1d(relative)[None, :]))
        return np.argmin(gaps, axis=0).reshape(np.shape(relative))

    def pulltoy_actions(self, ball_angle: np.ndarray) -> np.ndarray:
        """Return the action that heads for the ball at each bearing (rad)."""
        ball_angle = np.asarray(ball_angle)
        if self.relative_to_ball:
            return np.zeros(ball_angle.shape, dtype=np.intp)
        step = 2.0 * math.pi / self.size
        nearest = np.floor(ball_angle * (1.0 / step) + 0.5).astype(np.intp)
        return nearest + self.size * (nearest < 0)
