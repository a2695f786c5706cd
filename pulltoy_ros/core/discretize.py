"""
The paper's discrete state: where the ball and the opponent goal are, and how the ball moves.

Every quantity is measured from the centre of the robot's front edge (the point the
Pulltoy law pulls, :meth:`~pulltoy_ros.core.world.World.front`), relative to its heading.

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
bins is ``len(edges) + 1``. An angle on a bin edge falls in the bin counter-clockwise
of it. The observation is one compiled loop over the component-major state (9, N) of
:attr:`World.state` (:func:`pulltoy_ros.core.kernels.observe_world`), so the learner node
(N = 1) and the trainer (N in thousands) share the code. Angle bins come from comparing
the robot-frame vector with the bins' edge directions, not from an angle; the angles of
:class:`Observation` (atan2) are for the API (the learner node publishes phi_f as one).
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.kernels import ANGLE_BINS, VELOCITY_CLASSES
from pulltoy_ros.core.world import STATE_SIZE, WorldConfig

ANGLE_BIN_WIDTH = 2.0 * math.pi / ANGLE_BINS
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
        goal_x, goal_y = self.world.opponent_goal
        o = np.array([self.world.robot_half_size, goal_x, goal_y,
                      self.still_speed * self.still_speed, len(self.ball_edges),
                      len(self.goal_edges), *self.ball_edges, *self.goal_edges])
        object.__setattr__(self, 'parameters', o)  # the kernels' O_* vector

    @property
    def shape(self) -> tuple[int, int, int, int, int]:
        """Bins per digit: ball angle, ball distance, goal angle, goal distance, velocity."""
        return (ANGLE_BINS, len(self.ball_edges) + 1, ANGLE_BINS, len(self.goal_edges) + 1,
                VELOCITY_CLASSES)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def observe(self, state: np.ndarray) -> Observation:
        """Return the features and state index of every column of the (9, N) state."""
        state = np.ascontiguousarray(state, dtype=np.float64)
        if state.ndim != 2 or state.shape[0] != STATE_SIZE:
            raise ConfigError(f'state must have shape ({STATE_SIZE}, N), got {state.shape}')
        n = state.shape[1]
        index = np.empty(n, dtype=np.intp)
        features = np.empty((4, n))
        kernels.observe_worlds(state, np.empty((2, n)), np.full(n, np.nan), self.parameters,
                               index, np.empty((kernels.OBSERVED_ROWS, n)), features)
        return Observation(index, *features)

    def decode(self, index) -> tuple[np.ndarray, ...]:
        """Digits (ball angle, ball distance, goal angle, goal distance, velocity) of an index."""
        return np.unravel_index(np.asarray(index), self.shape)

    def ball_angle_centres(self) -> np.ndarray:
        """Centre angle (rad, (-pi, pi]) of the ball-angle bin of every state index."""
        bins = self.decode(np.arange(self.size))[0]
        return bin_centres(bins)


def angle_bins(angle) -> np.ndarray:
    """Bin 0..11 of the directions at ``angle`` (rad): 30 deg wide, bin 0 centred on 0, CCW."""
    angle = np.asarray(angle, dtype=float)
    bins = np.empty(angle.shape, dtype=np.intp)
    kernels.angle_bins_of(np.cos(angle).ravel(), np.sin(angle).ravel(), bins.reshape(-1))
    return bins


def distance_bins(distance, edges) -> np.ndarray:
    """Bin k of each distance against ``edges``: ``edges[k-1] <= d < edges[k]``."""
    distance = np.asarray(distance, dtype=float)
    rings = np.empty(distance.shape, dtype=np.intp)
    kernels.distance_rings(distance.ravel(), np.asarray(edges, dtype=float), rings.reshape(-1))
    return rings


def bin_centres(bins) -> np.ndarray:
    """Centre angle in (-pi, pi] of angle bins 0..11 (bin 6, behind, is +pi)."""
    bins = np.asarray(bins)
    return np.where(bins > ANGLE_BINS // 2, bins - ANGLE_BINS, bins) * ANGLE_BIN_WIDTH
