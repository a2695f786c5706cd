"""
Batch simulation of N independent soccer worlds: one robot, one ball, two goals.

This is the project's only physics; the sim node runs it with N = 1, the trainer and
the experiments with N in the thousands.

Description
    IEEE VSS / MiroSot field, ``field_length`` x ``field_width`` (1.50 x 1.30 m),
    origin at the centre, x towards the opponent goal, y to the left, yaw
    counter-clockwise (REP 103). Walls all round, with a goal mouth ``goal_width`` wide
    centred on each short wall: the opponent goal at x = +length/2, the own goal at
    x = -length/2. A square two-wheeled robot (side ``robot_size``, wheels
    ``wheel_separation`` apart) and a ball that rolls, decelerates, bounces off walls
    and goal posts (the walls' ends, points) and is pushed by the robot.

Action
    Commanded wheel speeds ``(v_right, v_left)`` in m/s, each of shape (N,). They are
    scaled to ``max_wheel_speed`` (keeping their ratio: the curvature the law asked for)
    and become the wheels' targets. Non-finite commands raise ``ConfigError``.

Physics (defaults: the ``vss`` robot; :mod:`pulltoy_ros.core.robots` has the profiles)
    Each control period (25 ms) runs ``substeps`` physics steps (5 of 5 ms, as
    rc-robosim does). Every choice below comes from the reference (rc-robosim 1.2 under
    rSoccer 1.4, its source and probes of it); none was tuned to a result.

    - Wheels. ``v_right``/``v_left`` are the ground speeds of the wheels (the body's
      velocity at each wheel). In every substep each moves towards its target by at
      most ``max_wheel_accel * h``, on its own: the robot's acceleration is limited by
      tyre grip (friction 0.8 g), not by motor torque, and each tyre slips at its own
      grip limit. So when both wheels are limited at once both change at the full rate
      and, while they ramp, the path does not have the commanded curvature (from rest
      towards (1.2, 0.6) m/s the robot drives straight for 79 ms, then bends). Taking
      the robot's yaw inertia as M (L/2)^2 is what makes the two wheels independent.
      Full speed from rest takes ``max_wheel_speed / max_wheel_accel`` (0.16 s), and a
      stop from full speed ``v^2 / (2 a)`` (9.4 cm).
    - Spin. The turn rate is held to ``max_turn_rate`` (29.7 rad/s, where the wheels
      would give 2 v_max / L = 30.9): spinning faster the tyres slip, so the two ground
      speeds close in on their mean (a spin on the spot settles at +-1.151 m/s). Only
      near-spins are affected; the grip limit makes a spin from rest take 0.15 s.
    - Ball on the ground. It rolls (its spin matches its velocity) and slows at
      ``ball_deceleration`` (0.140 m/s^2: rolling friction 0.01 on a solid sphere,
      10/7 x 0.01 x g), without drag. Every velocity a ball gets from a start or a
      placement is a rolling ball's.
    - Slide to roll. A hit changes the ball's velocity but not its spin; the ball
      slides until it rolls again, keeping 1 / (1 + I/(m r^2)) = 5/7 of the change
      (angular momentum about the ground contact is conserved). The slide lasts about
      15 ms at 0.5 m/s, so it is resolved at once: a position error below a millimetre.
    - Walls and posts. A rolling ball keeps ``wall_restitution`` (0.3) of its normal
      speed and ``wall_tangential_restitution`` (0.76) of its tangential speed once
      rolling again (measured; a rigid sphere with restitution 0.5 at the contact and
      sticking wall friction gives 0.28 and 0.71), and does not bounce below
      ``bounce_min_speed`` (0.1 m/s) of normal speed.
    - Robot and ball. The robot has mass (``robot_mass``) and the contact has no
      restitution and friction ``robot_friction`` (0.5) on the face: the normal impulse
      stops the closing speed, shared by the two bodies' inverse masses at the contact
      (the robot along its heading and in yaw; its tyres hold it sideways), the
      friction impulse is at most 0.5 times it and never reverses the slip; the ball
      then slides to rolling (above), and the robot's wheels lose the opposite impulse
      (then the grip brings them back). Driven straight, the robot carries the ball on
      its face; on a curve the face slides past the ball. A ball pressed into a wall
      holds the robot back (the robot gives way).

    With ``max_wheel_accel = inf`` (the ``ideal`` robot) the wheels take their targets
    at once and the robot cannot be moved by the ball (infinite grip); with
    ``robot_friction = 0`` and ``ball_inertia_ratio = 0`` as well, a contact reflects
    the closing speed with ``robot_restitution``.

State (component-major array ``World.state`` of shape (9, N), SI units)
    ====  ============  ======  =====================================
    idx   name          unit    range
    ====  ============  ======  =====================================
    0     robot_x       m       inside the field, less the robot
    1     robot_y       m       inside the field, less the robot
    2     robot_yaw     rad     (-pi, pi]
    3     v_right       m/s     [-max_wheel_speed, max_wheel_speed], ground speed
    4     v_left        m/s     [-max_wheel_speed, max_wheel_speed], ground speed
    5     ball_x        m       field, or inside a goal once scored
    6     ball_y        m       inside the field, less the ball
    7     ball_vx       m/s
    8     ball_vy       m/s
    ====  ============  ======  =====================================

Events
    ``ball_distance()`` is d_b, from the centre of the robot's front edge to the ball's
    centre; the ball is *caught* when d_b < ``catch_distance`` (0.04 m: the ball touching
    the front face within about 3 cm of its middle). ``scored`` is +1 when the ball's
    centre crossed the opponent goal line inside the mouth, -1 for the own goal; a
    scored ball stays in the goal.

Starting state
    See :class:`Scenario`. Randomness comes only from the ``numpy.random.Generator``
    given to :meth:`World.reset`.

Implementation
    The step is one compiled loop over the worlds (:func:`pulltoy_ros.core.kernels.
    step_worlds`, numba, no fastmath) that the sim node (N = 1), the experiments and the
    trainer all run; the constants reach it as :attr:`World.physics`
    (:func:`physics_parameters`). Within a substep the heading is carried by rotation
    through half a turn, whose cos and sin come from their Taylor series; the cos and sin
    of the new yaw (:meth:`World.heading`) are the step's only trigonometry.

Determinism
    Each world is computed alone, by the same IEEE operations in the same order, so a
    world gives bit-identical results alone or inside a batch, from the same start and
    commands.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import NamedTuple

import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.control import require_finite
from pulltoy_ros.core.errors import ConfigError, parse_choice
from pulltoy_ros.core.geometry import bearing, wrap_angle
from pulltoy_ros.core.kernels import (  # noqa: F401 - the state rows are this module's API
    BALL_VX, BALL_VY, BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, STATE_SIZE, V_LEFT, V_RIGHT)
from pulltoy_ros.core.rows import world_rows


# Fields that may be inf: instant wheels, no spin limit, a robot no ball can move.
UNBOUNDED_FIELDS = ('max_wheel_accel', 'max_turn_rate', 'robot_mass')
FRACTION_FIELDS = ('wall_restitution', 'wall_tangential_restitution', 'robot_restitution')
GRAVITY = 9.81  # m/s^2


@dataclasses.dataclass(frozen=True)
class WorldConfig:
    """
    Physical constants of one world; all SI (m, s, rad, kg).

    The defaults are the ``vss`` robot and ball: the IEEE VSS robot of rc-robosim (the
    ODE physics under rSoccer), from its source and from probes of it. The named
    profiles are in :mod:`pulltoy_ros.core.robots`; ``robot`` names the profile a
    config was made from, and goes into bags and Q-tables. The :class:`World`
    docstring says what each constant does and why.
    """

    robot: str = 'vss'                  # profile name (robots.ROBOTS)
    field_length: float = 1.50          # m, along x (goal to goal)
    field_width: float = 1.30           # m, along y
    goal_width: float = 0.40            # m, mouth centred on each short wall
    robot_size: float = 0.075           # m, side of the square robot
    wheel_separation: float = 0.0775    # m, L of eq. (1.1), between the wheels' centres
    max_wheel_speed: float = 1.198      # m/s, 440 rpm at a 26 mm wheel
    max_wheel_accel: float = 7.6        # m/s^2 per wheel: tyre grip, 0.8 g; inf: instant
    max_turn_rate: float = 29.7         # rad/s, fastest spin (the tyres slip); inf: none
    robot_mass: float = 0.153           # kg, body, wheels and casters; inf: never pushed
    ball_radius: float = 0.0215         # m
    ball_mass: float = 0.043            # kg, a golf ball
    ball_deceleration: float = 10.0 / 7.0 * 0.01 * GRAVITY  # m/s^2, rolling friction 0.01
    ball_inertia_ratio: float = 0.4     # I / (m r^2): 0.4 solid sphere; 0: no slide-to-roll
    wall_restitution: float = 0.3       # normal speed kept off a wall, once rolling again
    wall_tangential_restitution: float = 0.76  # tangential speed kept (wall friction)
    bounce_min_speed: float = 0.1       # m/s of normal speed below which nothing bounces
    robot_restitution: float = 0.0      # ball bounce off the robot's faces
    robot_friction: float = 0.5         # ball/robot contact friction coefficient
    control_period: float = 1.0 / 40.0  # s between commands
    substeps: int = 5                   # physics steps per control period
    catch_distance: float = 0.04        # m, d_b below which the ball counts as caught

    def __post_init__(self):
        if not isinstance(self.robot, str) or not self.robot:
            raise ConfigError(f'WorldConfig.robot must be a profile name, got {self.robot!r}')
        for field in dataclasses.fields(self):
            if field.name == 'robot':
                continue
            value = getattr(self, field.name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ConfigError(f'WorldConfig.{field.name} must be a number, got {value!r}')
            infinite_allowed = field.name in UNBOUNDED_FIELDS
            if math.isnan(value) or value < 0 or (math.isinf(value) and not infinite_allowed):
                raise ConfigError(
                    f'WorldConfig.{field.name} must be finite and >= 0, got {value!r}')
        for name in ('field_length', 'field_width', 'robot_size', 'wheel_separation',
                     'max_wheel_speed', 'max_wheel_accel', 'max_turn_rate', 'robot_mass',
                     'ball_radius', 'ball_mass', 'control_period', 'catch_distance'):
            if getattr(self, name) <= 0:
                raise ConfigError(f'WorldConfig.{name} must be > 0, got {getattr(self, name)}')
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ConfigError(f'WorldConfig.substeps must be an integer >= 1, got {self.substeps}')
        if self.goal_width >= self.field_width:
            raise ConfigError(f'WorldConfig.goal_width {self.goal_width} must be smaller than '
                              f'field_width {self.field_width}')
        if max(getattr(self, name) for name in FRACTION_FIELDS) > 1:
            raise ConfigError('WorldConfig restitutions must be in [0, 1]')

    @property
    def instant_wheels(self) -> bool:
        """Whether the wheels take any commanded speed at once (no grip limit)."""
        return math.isinf(self.max_wheel_accel)

    @property
    def half_length(self) -> float:
        return self.field_length / 2.0

    @property
    def half_width(self) -> float:
        return self.field_width / 2.0

    @property
    def robot_half_size(self) -> float:
        return self.robot_size / 2.0

    @property
    def opponent_goal(self) -> tuple[float, float]:
        """Centre of the opponent goal mouth (the one the robot attacks)."""
        return self.half_length, 0.0

    @property
    def own_goal(self) -> tuple[float, float]:
        """Centre of the own goal mouth (the one the robot defends)."""
        return -self.half_length, 0.0


class Scenario(enum.StrEnum):
    """How :meth:`World.reset` places robot and ball."""

    RANDOM = 'random'          # robot and still ball anywhere, random heading
    GIVEN = 'given'            # the Placement passed to reset, in every world
    MOVING_BALL = 'moving_ball'  # random, ball rolling in a random direction at 0.2-0.6 m/s
    DEFENSE = 'defense'        # ball in the far half rolling at 0.4-0.7 m/s into the own goal

    @classmethod
    def parse(cls, name: str) -> Scenario:
        return parse_choice(cls, name, 'scenario')


class Placement(NamedTuple):
    """A start: robot pose and ball position/velocity (SI, field frame)."""

    robot_x: float
    robot_y: float
    robot_yaw: float
    ball_x: float
    ball_y: float
    ball_vx: float = 0.0
    ball_vy: float = 0.0


MIN_START_GAP = 0.10  # m between robot and ball centres at a random start
START_CODES = {Scenario.RANDOM: kernels.START_RANDOM,  # the scenarios that draw
               Scenario.MOVING_BALL: kernels.START_MOVING_BALL,
               Scenario.DEFENSE: kernels.START_DEFENSE}


def start_draws(c: WorldConfig, scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return the (low, high) of each uniform draw of a random start, and what it is scaled by.

    One row per draw, in draw order (yaw, robot x y, ball x y, then the ball's velocity), as
    ``kernels.place_starts`` reads them. A position is a fraction of its span (scale 1: the
    draw is the position): robot and ball stay clear of the walls by their size.
    """
    robot_margin = c.robot_size
    ball_margin = 2 * c.ball_radius
    if scenario is Scenario.DEFENSE:
        # Robot anywhere but the far end; ball in the far half heading for the mouth.
        rows = [(-math.pi, math.pi, 1.0), (-c.half_length + robot_margin, 0.3, 1.0),
                (-1.0, 1.0, c.half_width - robot_margin), (0.0, c.half_length - 0.2, 1.0),
                (-1.0, 1.0, c.half_width - 0.2), (-1.0, 1.0, c.goal_width / 2 - c.ball_radius),
                (0.4, 0.7, 1.0)]
    else:
        rows = [(-math.pi, math.pi, 1.0), (-1.0, 1.0, c.half_length - robot_margin),
                (-1.0, 1.0, c.half_width - robot_margin), (-1.0, 1.0, c.half_length - ball_margin),
                (-1.0, 1.0, c.half_width - ball_margin)]
        if scenario is Scenario.MOVING_BALL:
            rows += [(-math.pi, math.pi, 1.0), (0.2, 0.6, 1.0)]  # heading, speed
    low, high, scale = np.array(rows).T.copy()  # each contiguous: one type for numba
    return low[:, None], high[:, None], scale


def physics_parameters(c: WorldConfig) -> np.ndarray:
    """
    Return the constants of ``c`` as the step kernel reads them (kernels.P_*).

    Derived values are computed here as the formulas of the World docstring write them,
    so the kernel multiplies by the same numbers whatever N is.
    """
    p = np.zeros(kernels.PHYSICS_SIZE)
    h = c.control_period / c.substeps
    spin = c.ball_inertia_ratio
    instant = c.instant_wheels
    movable = not (instant or math.isinf(c.robot_mass))
    rigid = (instant or math.isinf(c.robot_mass)) and c.robot_friction == 0 and spin == 0
    reach = c.robot_half_size * math.sqrt(2.0) + c.ball_radius
    p[kernels.P_HALF_LENGTH] = c.half_length
    p[kernels.P_HALF_WIDTH] = c.half_width
    p[kernels.P_GOAL_HALF_WIDTH] = c.goal_width / 2
    p[kernels.P_ROBOT_HALF] = c.robot_half_size
    p[kernels.P_BALL_RADIUS] = c.ball_radius
    p[kernels.P_BALL_LIMIT_X] = c.half_length - c.ball_radius
    p[kernels.P_BALL_LIMIT_Y] = c.half_width - c.ball_radius
    p[kernels.P_MAX_SPEED] = c.max_wheel_speed
    p[kernels.P_INSTANT] = float(instant)
    p[kernels.P_ACCEL_STEP] = c.max_wheel_accel * h
    p[kernels.P_TURN_LIMIT] = c.max_turn_rate * c.wheel_separation
    p[kernels.P_INV_SEPARATION] = 1.0 / c.wheel_separation
    p[kernels.P_H] = h
    p[kernels.P_HALF_H] = 0.5 * h
    p[kernels.P_PERIOD] = c.control_period
    p[kernels.P_SUBSTEPS] = c.substeps
    p[kernels.P_DECEL_STEP] = c.ball_deceleration * h
    p[kernels.P_REACH_SQUARED] = reach * reach
    p[kernels.P_RIGID] = float(rigid)
    p[kernels.P_PUSH_FACTOR] = 1.0 + c.robot_restitution
    p[kernels.P_MOVABLE] = float(movable)
    p[kernels.P_MASS_RATIO] = c.ball_mass / c.robot_mass if movable else 0.0
    p[kernels.P_TURN_ARM] = 1.0 / (0.5 * c.wheel_separation) ** 2  # m r^2 / I per r^2
    p[kernels.P_BALL_TANGENT] = math.inf if spin == 0 else 1.0 + 1.0 / spin  # inverse mass
    p[kernels.P_FRICTION] = c.robot_friction
    p[kernels.P_ROLLS] = 1.0 / (1.0 + spin)
    p[kernels.P_TWO_OVER_L] = 2.0 / c.wheel_separation
    p[kernels.P_WALL_RESTITUTION] = c.wall_restitution
    p[kernels.P_WALL_TANGENTIAL] = c.wall_tangential_restitution
    p[kernels.P_BOUNCE_MIN] = c.bounce_min_speed
    # Wheel speeds stay within +-max_wheel_speed, and their difference within the turn limit.
    largest_half_turn = (min(2.0 * c.max_wheel_speed, p[kernels.P_TURN_LIMIT])
                         / c.wheel_separation * h / 2)
    p[kernels.P_SERIES] = float(largest_half_turn <= kernels.SERIES_LIMIT)
    return p


class World:
    """N worlds stepped together; see the module docstring for the contract."""

    def __init__(self, config: WorldConfig | None = None, n: int = 1):
        if n < 1:
            raise ConfigError(f'number of worlds must be >= 1, got {n}')
        self.config = config or WorldConfig()
        self.state = np.zeros((STATE_SIZE, n))

    @property
    def config(self) -> WorldConfig:
        """Return the constants every world runs on; a new one applies from the next step."""
        return self._config

    @config.setter
    def config(self, value: WorldConfig) -> None:
        self._config = value
        self.physics = physics_parameters(value)
        self._start_draws = {scenario: start_draws(value, scenario) for scenario in START_CODES}

    @property
    def state(self) -> np.ndarray:
        """Return the component-major state array, (9, N), writable in place."""
        return self._state

    @state.setter
    def state(self, value: np.ndarray) -> None:
        """Replace the state by a copy of a (9, N) one (N may change); scores are cleared."""
        value = np.asarray(value, dtype=np.float64)
        if value.ndim != 2 or value.shape[0] != STATE_SIZE or value.shape[1] < 1:
            raise ConfigError(f'World.state must have shape ({STATE_SIZE}, N), got {value.shape}')
        self.n = value.shape[1]
        self._state = world_rows(value.shape)
        self._state[...] = value
        self.scored = world_rows(self.n, np.int8)
        # cos and sin of the yaws in _heading_yaw (NaN: not computed), kept by the kernels.
        self._heading = world_rows((2, self.n))
        self._heading_yaw = world_rows(self.n, fill=np.nan)
        self._commands = world_rows((2, self.n))
        self._scratch = world_rows((kernels.SCRATCH_ROWS, self.n))  # the kernels' passes

    # -- starts -----------------------------------------------------------------------

    def reset(self, rng: np.random.Generator, scenario: Scenario = Scenario.RANDOM,
              mask: np.ndarray | None = None, placement: Placement | None = None) -> None:
        """Draw new starts for the worlds in ``mask`` (all if None) from ``rng``."""
        index = np.arange(self.n) if mask is None else np.flatnonzero(mask)
        if index.size:
            self.place(index, self.starts(rng, scenario, index.size, placement))

    def starts(self, rng: np.random.Generator, scenario: Scenario, count: int,
               placement: Placement | None = None) -> np.ndarray:
        """Draw ``count`` starting states, (9, count), as :meth:`reset` would."""
        if scenario is Scenario.GIVEN:
            if placement is None:
                raise ConfigError('scenario "given" needs a placement')
            return self._given(placement, count)
        return self._sample(rng, scenario, count)

    def place(self, index: np.ndarray, start: np.ndarray) -> None:
        """Put the worlds ``index`` in the (9, k) states ``start`` (from :meth:`starts`)."""
        self.state[:, index] = start
        self.scored[index] = 0

    def _given(self, placement: Placement, count: int) -> np.ndarray:
        values = require_finite('placement', np.asarray(placement, dtype=float))
        c = self.config
        margin_x = c.half_length - c.robot_half_size
        margin_y = c.half_width - c.robot_half_size
        if abs(placement.robot_x) > margin_x or abs(placement.robot_y) > margin_y:
            raise ConfigError(f'robot start ({placement.robot_x}, {placement.robot_y}) is '
                              'outside the field')
        if (abs(placement.ball_x) > c.half_length - c.ball_radius
                or abs(placement.ball_y) > c.half_width - c.ball_radius):
            raise ConfigError(f'ball start ({placement.ball_x}, {placement.ball_y}) is '
                              'outside the field')
        start = np.zeros((STATE_SIZE, count))
        columns = [ROBOT_X, ROBOT_Y, ROBOT_YAW, BALL_X, BALL_Y, BALL_VX, BALL_VY]
        start[columns] = values[:, None]
        start[ROBOT_YAW] = wrap_angle(start[ROBOT_YAW])
        return start

    def _sample(self, rng: np.random.Generator, scenario: Scenario, count: int) -> np.ndarray:
        low, high, scale = self._start_draws[scenario]
        start = np.zeros((STATE_SIZE, count))
        pending = np.arange(count)
        while pending.size:  # the worlds whose robot and ball came too close draw again
            draws = rng.uniform(low, high, (low.shape[0], pending.size))
            close = kernels.place_starts(start, pending, draws, scale, START_CODES[scenario],
                                         self.config.half_length, MIN_START_GAP)
            pending = pending[:close]
        return start

    # -- dynamics ---------------------------------------------------------------------

    def step(self, v_right, v_left) -> None:
        """
        Advance every world by one control period under the commanded wheel speeds.

        ``v_right`` / ``v_left`` are numbers or (N,) arrays; a non-finite one raises
        ConfigError and leaves every world as it was.
        """
        commands = self._commands
        commands[0] = v_right
        commands[1] = v_left
        bad = kernels.step_worlds(*self.arrays, commands)
        if bad >= 0:
            row, column = divmod(bad, self.n)
            name = 'v_right' if row == 0 else 'v_left'
            raise ConfigError(f'{name} command must be finite, got {commands[row, column]} '
                              f'(world {column})')

    @property
    def arrays(self) -> tuple[np.ndarray, ...]:
        """(state, scored, heading, heading_yaw, physics, scratch): what a kernel steps with."""
        return (self._state, self.scored, self._heading, self._heading_yaw, self.physics,
                self._scratch)

    def heading(self) -> np.ndarray:
        """
        Return the (2, N) cos and sin of every robot's yaw (read-only).

        Kept by the kernels for the yaws they were computed from (a step leaves those of
        the new yaws), checked against the yaw row, so writing ``state`` directly is safe.
        """
        kernels.refresh_headings(self._state, self._heading, self._heading_yaw)
        return self._heading

    # -- observations -------------------------------------------------------------------

    def front(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre of each robot's front edge, the point the Pulltoy law pulls."""
        cos_yaw, sin_yaw = self.heading()
        half = self.config.robot_half_size
        return self._state[ROBOT_X] + half * cos_yaw, self._state[ROBOT_Y] + half * sin_yaw

    def ball_distance(self) -> np.ndarray:
        """d_b: distance from the robot's front edge centre to the ball's centre (m)."""
        # The same operations as the observation kernel's, so that a catch here is a
        # catch there, bit for bit.
        front_x, front_y = self.front()
        dx = self._state[BALL_X] - front_x
        dy = self._state[BALL_Y] - front_y
        return np.sqrt(dx * dx + dy * dy)

    def caught(self) -> np.ndarray:
        """Worlds whose ball is within ``catch_distance`` of the robot's front edge."""
        return self.ball_distance() < self.config.catch_distance

    def bearing_from_front(self, target_x, target_y) -> np.ndarray:
        """phi_f of eq. (1.2): angle from the front edge centre to a target, vs heading."""
        front_x, front_y = self.front()
        return bearing(front_x, front_y, self._state[ROBOT_YAW], target_x, target_y)

    def bearing_from_centre(self, target_x, target_y) -> np.ndarray:
        """Omega of eq. (1.1): angle from the robot's centre to a target, vs heading."""
        s = self._state
        return bearing(s[ROBOT_X], s[ROBOT_Y], s[ROBOT_YAW], target_x, target_y)
