"""
The paper's discrete state: where the ball and the opponent goal are, and how the ball moves.

Every quantity is measured from the centre of the robot's front edge (the point the
Pulltoy law pulls, :func:`~pulltoy_ros.core.geometry.front_point`), relative to its heading.

State index (default 12 x 4 x 12 x 4 x 5 = 11,520 states), most significant first
    =====  =================  =====  =========================================
    digit  name               bins   meaning
    =====  =================  =====  =========================================
    0      ball angle         12     30 deg bins, bin 0 centred on straight ahead,
                                     counted counter-clockwise (bin 1 = 15..45 deg left,
                                     bin 6 = behind, bin 11 = 15..45 deg right)
    1      ball distance      4      d_b against ``ball_edges`` (default 0.1, 0.3, 0.6 m)
    2      goal angle         12     as the ball angle, to the opponent goal centre
    3      goal distance      4      d_g against ``goal_edges`` (default 0.3, 0.6, 1.0 m)
    4      ball velocity      5      0 still (speed < ``still_speed``, 0.05 m/s); else the
                                     velocity's direction against the robot->ball line:
                                     1 away, 2 crossing to the robot's left, 3 towards,
                                     4 crossing to the right (90 deg sectors)
    =====  =================  =====  =========================================

A distance d falls in bin k when ``edges[k-1] <= d < edges[k]``; the number of distance
bins is ``len(edges) + 1``. Everything works on the component-major state array (9, N)
of :attr:`World.state`, so the learner node (N = 1) and the trainer (N in thousands)
share the code.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.geometry import heading_of
from pulltoy_ros.core.world import (
    BALL_VX, BALL_VY, BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, selected_columns, WorldConfig)

ANGLE_BINS = 12
ANGLE_BIN_WIDTH = 2.0 * math.pi / ANGLE_BINS
VELOCITY_CLASSES = 5
VELOCITY_NAMES = ('still', 'away', 'crossing left', 'towards', 'crossing right')


def check_edges(name: str, edges) -> tuple[float, ...]:
    """Return ``edges`` as a tuple, or raise ConfigError unless finite, > 0, increasing."""
    values = tuple(float(e) for e in edges)
    if not values:
        raise ConfigError(f'{name} needs at least one edge, got {edges!r}')
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise ConfigError(f'{name} must be finite and > 0, got {values}')
    if any(b <= a for a, b in zip(values, values[1:])):
        raise ConfigError(f'{name} must be strictly increasing, got {values}')
    return values


class Observation(NamedTuple):
    """What the learner sees of N worlds: continuous features and the discrete index."""

    index: np.ndarray          # (N,) intp state index
    ball_angle: np.ndarray     # rad, (-pi, pi], from the front edge centre vs heading
    ball_distance: np.ndarray  # m, d_b
    goal_angle: np.ndarray     # rad, to the opponent goal centre
    goal_distance: np.ndarray  # m, d_g


@dataclasses.dataclass(frozen=True)
class StateSpace:
    """Discretization of the (9, N) world state; see the module docstring."""

    world: WorldConfig = dataclasses.field(default_factory=WorldConfig)
    ball_edges: tuple[float, ...] = (0.1, 0.3, 0.6)
    goal_edges: tuple[float, ...] = (0.3, 0.6, 1.0)
    still_speed: float = 0.05

    def __post_init__(self):
        object.__setattr__(self, 'ball_edges', check_edges('ball_edges', self.ball_edges))
        object.__setattr__(self, 'goal_edges', check_edges('goal_edges', self.goal_edges))
        if not (math.isfinite(self.still_speed) and self.still_speed > 0):
            raise ConfigError(f'still_speed must be finite and > 0, got {self.still_speed!r}')
        # Ball and goal edges as the rows of one array (the shorter padded with inf, which
        # no distance reaches), so that both distances are binned by one comparison.
        rows = np.full((2, max(len(self.ball_edges), len(self.goal_edges))), np.inf)
        rows[0, :len(self.ball_edges)] = self.ball_edges
        rows[1, :len(self.goal_edges)] = self.goal_edges
        object.__setattr__(self, '_edge_rows', rows)

    @property
    def shape(self) -> tuple[int, int, int, int, int]:
        """Bins per digit: ball angle, ball distance, goal angle, goal distance, velocity."""
        return (ANGLE_BINS, len(self.ball_edges) + 1, ANGLE_BINS, len(self.goal_edges) + 1,
                VELOCITY_CLASSES)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def observe(self, state: np.ndarray, heading: np.ndarray | None = None) -> Observation:
        """
        Return the features and state index of every column of the (9, N) state.

        ``heading`` is the (2, N) cos and sin of the yaws if known (:meth:`World.heading`).
        """
        if heading is None:
            heading = heading_of(state[ROBOT_YAW])
        cos_yaw, sin_yaw = heading
        front_x, front_y = state[ROBOT_X:ROBOT_Y + 1] + self.world.robot_half_size * heading
        # Rows: ball, opponent goal; both targets go through one set of numpy calls.
        goal_x, goal_y = self.world.opponent_goal
        dx = np.empty(heading.shape)
        dy = np.empty(heading.shape)
        np.subtract(state[BALL_X], front_x, out=dx[0])
        np.subtract(goal_x, front_x, out=dx[1])
        np.subtract(state[BALL_Y], front_y, out=dy[0])
        np.subtract(goal_y, front_y, out=dy[1])
        # Rotating into the robot frame gives angles in (-pi, pi] with no wrap needed.
        angle = np.arctan2(cos_yaw * dy - sin_yaw * dx, cos_yaw * dx + sin_yaw * dy)
        distance = np.sqrt(dx * dx + dy * dy)
        bins = angle_bins(angle)
        rings = distance_bins(distance, self._edge_rows)
        index = bins[0] * (len(self.ball_edges) + 1)
        index += rings[0]
        index *= ANGLE_BINS
        index += bins[1]
        index *= len(self.goal_edges) + 1
        index += rings[1]
        index *= VELOCITY_CLASSES
        index += self.velocity_classes(state[BALL_VX], state[BALL_VY], dx[0], dy[0])
        return Observation(index, angle[0], distance[0], angle[1], distance[1])

    def velocity_classes(self, vx, vy, line_x, line_y) -> np.ndarray:
        """Class 0..4 of the ball velocity (vx, vy) against the robot->ball line."""
        moving = vx * vx + vy * vy >= self.still_speed * self.still_speed
        classes = np.zeros(moving.shape, dtype=np.intp)
        if not moving.any():  # every ball still (most steps of the ball tasks)
            return classes
        columns = selected_columns(moving)
        vx, vy, line_x, line_y = vx[columns], vy[columns], line_x[columns], line_y[columns]
        along = vx * line_x + vy * line_y
        across = line_x * vy - line_y * vx
        lengthwise = np.abs(along) >= np.abs(across)
        # away 1 / towards 3 when lengthwise, left 2 / right 4 otherwise; still 0.
        selected = (np.where(lengthwise, along, across) <= 0).astype(np.intp)
        selected *= 2
        selected += 2 - lengthwise
        selected *= moving[columns]
        classes[columns] = selected
        return classes

    def decode(self, index) -> tuple[np.ndarray, ...]:
        """Digits (ball angle, ball distance, goal angle, goal distance, velocity) of an index."""
        return np.unravel_index(np.asarray(index), self.shape)

    def ball_angle_centres(self) -> np.ndarray:
        """Centre angle (rad, (-pi, pi]) of the ball-angle bin of every state index."""
        bins = self.decode(np.arange(self.size))[0]
        return bin_centres(bins)


def angle_bins(angle: np.ndarray) -> np.ndarray:
    """Bin 0..11 of angles in (-pi, pi]: 30 deg wide, bin 0 centred on 0, counter-clockwise."""
    # floor(angle / width + 12.5) is in [6, 18]; 12..18 fold back to 0..6 (no % on purpose).
    bins = np.floor(angle * (1.0 / ANGLE_BIN_WIDTH) + (ANGLE_BINS + 0.5)).astype(np.intp)
    bins -= ANGLE_BINS * (bins >= ANGLE_BINS)
    return bins


def distance_bins(distance: np.ndarray, edges) -> np.ndarray:
    """
    Bin k of each distance: ``edges[k-1] <= d < edges[k]`` (comparisons beat searchsorted).

    ``edges`` (E,) bins distances of any shape; (R, E) bins the rows of (R, N) distances,
    each by its own edges.
    """
    edges = np.asarray(edges, dtype=float)
    distance = np.asarray(distance)
    return (distance[..., None, :] >= edges[..., None]).sum(axis=-2, dtype=np.intp)


def bin_centres(bins) -> np.ndarray:
    """Centre angle in (-pi, pi] of angle bins 0..11 (bin 6, behind, is +pi)."""
    bins = np.asarray(bins)
    return np.where(bins > ANGLE_BINS // 2, bins - ANGLE_BINS, bins) * ANGLE_BIN_WIDTH
