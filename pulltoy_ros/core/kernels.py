"""
The compiled core: world step, observation, rewards and Q-learning as loops over worlds.

This is the fast path. The plain reference it must agree with, one world written as the
equations read, is :mod:`pulltoy_ros.core.equations`; ``test/core/test_equations.py``
pins the two together.

Every function here is ``numba.njit(cache=True)`` without ``fastmath``: the loops do the
IEEE operations written, in the order written, so a world gives the same bits alone or in
a batch, and a run is the same run on every call. They take plain arrays and numbers
(``state`` (9, N), a parameter vector per concern, built by the Python classes that own
the meaning: :class:`~pulltoy_ros.core.world.World`,
:class:`~pulltoy_ros.core.discretize.StateSpace`, :class:`~pulltoy_ros.core.tasks.Rewards`,
:class:`~pulltoy_ros.core.actions.ActionSet`), so a new task, action set or controller adds
a code and its numbers, not a kernel.

All kernels live in this one file on purpose: numba's on-disk cache checks only the file
of a function, so a kernel calling a helper of another module would keep stale machine
code after that module changed. :func:`pulltoy_ros.core.compiled.compile_kernels`
compiles (or loads) them all and says how long it took; the nodes call it before they
announce themselves ready.

Transcendental calls are what bounds a step (each cos, sin or atan2 costs about as much
as the rest of a substep), so the kernels avoid them where the algebra allows:
the Pulltoy law takes the robot-frame unit vector to its target (cos phi and |sin phi|
are its components), the heading is carried across substeps by rotation, the half-turn of
a substep comes from its Taylor series (:func:`half_turn`, within an ulp of libm), and
angle bins come from comparisons with the bins' edge directions (:func:`angle_bin`). The
only trigonometry of a world step is the cos and sin of the new yaw.

The world step runs substep-major (a pass over all worlds per substep): the motion of
every world is one loop without calls or reloads of the constants, which LLVM compiles
to SIMD across worlds (4 doubles an instruction with AVX2), and only the few worlds near
a contact take the branchy contact code. Each world still gets the same IEEE operations
in the same order as alone (no fastmath, no reduction across worlds).
"""

from __future__ import annotations

import collections
import math

import numba
import numpy as np

# -- world state rows (World.state) ----------------------------------------------------------
ROBOT_X, ROBOT_Y, ROBOT_YAW, V_RIGHT, V_LEFT, BALL_X, BALL_Y, BALL_VX, BALL_VY = range(9)
STATE_SIZE = 9

# -- physics parameters (World.physics, built by world.physics_parameters) -------------------
(P_HALF_LENGTH, P_HALF_WIDTH, P_GOAL_HALF_WIDTH, P_ROBOT_HALF, P_BALL_RADIUS, P_BALL_LIMIT_X,
 P_BALL_LIMIT_Y, P_MAX_SPEED, P_INSTANT, P_ACCEL_STEP, P_TURN_LIMIT, P_INV_SEPARATION, P_H,
 P_HALF_H, P_PERIOD, P_SUBSTEPS, P_DECEL_STEP, P_REACH_SQUARED, P_RIGID, P_PUSH_FACTOR,
 P_MOVABLE, P_MASS_RATIO, P_TURN_ARM, P_BALL_TANGENT, P_FRICTION, P_ROLLS, P_TWO_OVER_L,
 P_WALL_RESTITUTION, P_WALL_TANGENTIAL, P_BOUNCE_MIN, P_SERIES) = range(31)
PHYSICS_SIZE = 31

TWO_PI = 2.0 * math.pi
INV_TWO_PI = 1.0 / TWO_PI
# Largest |angle| the half-turn series serves (more than any profile's 0.2 rad); beyond
# it libm does (a user's config with long substeps).
SERIES_LIMIT = 0.25
SHORT_SERIES_LIMIT = 0.08
# Taylor coefficients, highest first: (-1)^k / (2k+1)! for sin x / x, (-1)^k / (2k)! for cos.
SINE_SERIES = tuple((-1.0) ** k / math.factorial(2 * k + 1) for k in range(7, -1, -1))
COSINE_SERIES = tuple((-1.0) ** k / math.factorial(2 * k) for k in range(8, -1, -1))
SHORT_SINE_SERIES = SINE_SERIES[-5:]
SHORT_COSINE_SERIES = COSINE_SERIES[-6:]

# arithmetic (about half of a world step).
NUMBA_OPTIONS = {'cache': True, 'nogil': True, 'error_model': 'numpy', '_nrt': False}
kernel = numba.njit(**NUMBA_OPTIONS)
# The substep's pieces are inlined by numba: left to LLVM they stay calls, whose argument
# passing and status checks cost more than their arithmetic in the usual no-contact case.
inlined = numba.njit(inline='always', **NUMBA_OPTIONS)


@kernel
def wrap(angle):
    """Wrap an angle to (-pi, pi] (geometry.wrap_angle on one value)."""
    wrapped = angle + TWO_PI * math.floor((math.pi - angle) * INV_TWO_PI)
    return min(wrapped, math.pi)


@kernel
def quaternion_yaw(x, y, z, w):
    """Yaw of a quaternion in (-pi, pi] (roll and pitch ignored); NaN or inf stays as it is."""
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return wrap(yaw) if math.isfinite(yaw) else yaw


@kernel
def quaternion_yaws(x, y, z, w, out):
    """:func:`quaternion_yaw` of each quaternion (x[i], y[i], z[i], w[i]) into ``out``."""
    for i in range(out.size):
        out[i] = quaternion_yaw(x[i], y[i], z[i], w[i])


@inlined
def series_turn(angle):
    """
    (cos, sin) of a substep's half-turn |angle| <= 0.25 from its Taylor series.

    Up to 0.08 rad (every vss-physics robot: 31 rad/s x 2.5 ms) sin to x^9 and cos to
    x^10, beyond that to x^15 and x^16: the first term left out is below 1e-19 of the
    value, so the result is within rounding of the exact one (test_kernels checks it
    against libm to an ulp). No call: a loop over worlds using it stays SIMD.
    """
    t = angle * angle
    # Horner's rule from the highest term.
    if abs(angle) <= SHORT_SERIES_LIMIT:
        sine = SHORT_SINE_SERIES[0]
        for coefficient in SHORT_SINE_SERIES[1:]:
            sine = sine * t + coefficient
        cosine = SHORT_COSINE_SERIES[0]
        for coefficient in SHORT_COSINE_SERIES[1:]:
            cosine = cosine * t + coefficient
        return cosine, sine * angle
    sine = SINE_SERIES[0]
    for coefficient in SINE_SERIES[1:]:
        sine = sine * t + coefficient
    cosine = COSINE_SERIES[0]
    for coefficient in COSINE_SERIES[1:]:
        cosine = cosine * t + coefficient
    return cosine, sine * angle


@kernel
def half_turn(angle):
    """(cos, sin) of a substep's half-turn: :func:`series_turn` up to 0.25 rad, else libm."""
    if abs(angle) > SERIES_LIMIT:
        return math.cos(angle), math.sin(angle)
    return series_turn(angle)


@kernel
def fresh_heading(state, heading, heading_yaw, w):
    """Make ``heading[:, w]`` the cos and sin of world w's yaw, unless it already is."""
    yaw = state[ROBOT_YAW, w]
    cached = heading_yaw[w]
    if not (cached == yaw and math.copysign(1.0, cached) == math.copysign(1.0, yaw)):
        heading[0, w] = math.cos(yaw)
        heading[1, w] = math.sin(yaw)
        heading_yaw[w] = yaw


@kernel
def refresh_headings(state, heading, heading_yaw):
    for w in range(state.shape[1]):
        fresh_heading(state, heading, heading_yaw, w)


# -- the world step ------------------------------------------------------------------------
#
# The physics helpers take and return plain numbers (robot = (x, y, v_right, v_left),
# ball = (x, y, vx, vy)) and read the physics vector ``q`` (World.physics) by constant
# index.

@kernel
def rebound(q, normal_speed):
    """Factor of a ball's normal velocity off a wall or post: -restitution, 0 when slow."""
    if q[P_BOUNCE_MIN] == 0.0 or not abs(normal_speed) < q[P_BOUNCE_MIN]:
        return -q[P_WALL_RESTITUTION]
    return 0.0


@inlined
def hold_robot(half, half_length, half_width, x, y, cos_yaw, sin_yaw):
    """Keep the square inside the walls: its half-extent along x and y at this heading."""
    extent = half * (abs(cos_yaw) + abs(sin_yaw))
    limit_x = half_length - extent
    limit_y = half_width - extent
    return max(min(x, limit_x), -limit_x), max(min(y, limit_y), -limit_y)


@inlined
def roll_ball(h, decel_step, x, y, vx, vy):
    """Roll the ball one substep; rolling friction shortens its velocity, never reverses it."""
    # A still ball is a select, not an early return, so that a loop using it stays SIMD.
    rolling = not (vx == 0.0 and vy == 0.0)
    speed = math.sqrt(vx * vx + vy * vy)
    factor = max(1.0 - decel_step / max(speed, 1e-12), 0.0)
    if rolling:
        return x + vx * h, y + vy * h, vx * factor, vy * factor
    return x, y, vx, vy


@inlined
def contact_impulse(q, robot, ball, closing, slip, nx, ny, rx, ry, cos_yaw, sin_yaw):
    """
    Impulse of a ball/robot contact on the ball and on the robot's wheels (World docstring).

    ``closing`` and ``slip`` are the ball's velocity relative to the robot's surface point
    along the normal (nx, ny) and the tangent (n turned +90 deg), (rx, ry) the contact
    point from the robot's centre; impulses are written as the ball's velocity change.
    Returns (robot, ball).
    """
    tx = -ny
    ty = nx
    movable = q[P_MOVABLE] != 0.0
    ratio = q[P_MASS_RATIO]
    if movable:
        turn_arm = q[P_TURN_ARM]
        forward_n = nx * cos_yaw + ny * sin_yaw
        turn_n = rx * ny - ry * nx
        forward_t = tx * cos_yaw + ty * sin_yaw
        turn_t = rx * ty - ry * tx
        normal_mass = 1.0 + ratio * (forward_n * forward_n + turn_n * turn_n * turn_arm)
        coupling = ratio * (forward_n * forward_t + turn_n * turn_t * turn_arm)
        tangent_mass = q[P_BALL_TANGENT] + ratio * (forward_t * forward_t
                                                    + turn_t * turn_t * turn_arm)
    else:
        normal_mass = 1.0
        coupling = 0.0
        tangent_mass = q[P_BALL_TANGENT]
    push = min(closing, 0.0) * (-q[P_PUSH_FACTOR]) / normal_mass
    grip = q[P_FRICTION] * push
    slide = min(max(-(slip + push * coupling) / tangent_mass, -grip), grip)
    dvx = push * nx + slide * tx
    dvy = push * ny + slide * ty
    rolls = q[P_ROLLS]
    ball = (ball[0], ball[1], ball[2] + rolls * dvx, ball[3] + rolls * dvy)
    if movable:
        # The opposite impulse on the robot: forward speed and turn rate, as wheels.
        forward = ratio * (dvx * cos_yaw + dvy * sin_yaw)
        turn = ratio * (rx * dvy - ry * dvx) * q[P_TWO_OVER_L]
        top = q[P_MAX_SPEED]
        robot = (robot[0], robot[1], min(max(robot[2] - (forward + turn), -top), top),
                 min(max(robot[3] - (forward - turn), -top), top))
    return robot, ball


@inlined
def push_ball(q, robot, ball, linear, angular, cos_yaw, sin_yaw, robot_gives_way):
    """
    Resolve ball/robot overlap: move the ball out and apply the contact's impulse.

    With ``robot_gives_way`` the robot moves out instead (a ball pressed into a wall).
    Returns (whether the ball touched the robot, robot, ball).
    """
    half = q[P_ROBOT_HALF]
    radius = q[P_BALL_RADIUS]
    dx = ball[0] - robot[0]
    dy = ball[1] - robot[1]
    # Broad phase against the square's circumscribed circle; most worlds stop here.
    if not robot_gives_way and not dx * dx + dy * dy < q[P_REACH_SQUARED]:
        return False, robot, ball
    lx = cos_yaw * dx + sin_yaw * dy
    ly = cos_yaw * dy - sin_yaw * dx
    gx = lx - min(max(lx, -half), half)
    gy = ly - min(max(ly, -half), half)
    g = math.sqrt(gx * gx + gy * gy)
    if not g < radius:
        return False, robot, ball
    # Normal in the robot frame: from the nearest surface point, or, for a centre that
    # got inside the square, out through the face of least penetration.
    if g > 1e-12:
        nx = gx / g
        ny = gy / g
        surface_x = lx - gx
        surface_y = ly - gy
    elif abs(lx) > abs(ly):
        nx = -1.0 if lx < 0 else 1.0
        ny = 0.0
        surface_x = nx * half
        surface_y = ly
    else:
        nx = 0.0
        ny = -1.0 if ly < 0 else 1.0
        surface_x = lx
        surface_y = ny * half
    new_lx = surface_x + nx * radius
    new_ly = surface_y + ny * radius
    world_nx = cos_yaw * nx - sin_yaw * ny
    world_ny = sin_yaw * nx + cos_yaw * ny
    ball_x = robot[0] + cos_yaw * new_lx - sin_yaw * new_ly
    ball_y = robot[1] + sin_yaw * new_lx + cos_yaw * new_ly
    if robot_gives_way:
        robot = (robot[0] - (ball_x - ball[0]), robot[1] - (ball_y - ball[1]), robot[2],
                 robot[3])
    else:
        ball = (ball_x, ball_y, ball[2], ball[3])
    # Velocity of the robot's surface point at the contact (v + w x r).
    rx = cos_yaw * surface_x - sin_yaw * surface_y
    ry = sin_yaw * surface_x + cos_yaw * surface_y
    relative_x = ball[2] - (linear * cos_yaw - angular * ry)
    relative_y = ball[3] - (linear * sin_yaw + angular * rx)
    closing = relative_x * world_nx + relative_y * world_ny
    if q[P_RIGID] != 0.0:
        # An immovable, frictionless robot and a ball without slide-to-roll: a reflection
        # of the closing speed (the ideal robot).
        impulse = min(closing, 0.0) * q[P_PUSH_FACTOR]
        return True, robot, (ball[0], ball[1], ball[2] - impulse * world_nx,
                             ball[3] - impulse * world_ny)
    slip = relative_x * -world_ny + relative_y * world_nx
    robot, ball = contact_impulse(q, robot, ball, closing, slip, world_nx, world_ny, rx, ry,
                                  cos_yaw, sin_yaw)
    return True, robot, ball


@inlined
def bounce_off_post(q, ball, sign):
    """
    Bounce a ball in a goal mouth, short of the line, off the nearer post.

    The posts are the ends of the short walls, points at (sign * half_length,
    +-goal_width / 2): without them a ball that slid past a post would be mirrored across
    the goal line by the wall. Returns (whether it bounced, ball).
    """
    radius = q[P_BALL_RADIUS]
    x, y, vx, vy = ball
    post_x = sign * q[P_HALF_LENGTH]
    post_y = -q[P_GOAL_HALF_WIDTH] if y < 0 else q[P_GOAL_HALF_WIDTH]
    dx = x - post_x
    dy = y - post_y
    gap = math.sqrt(dx * dx + dy * dy)
    if not gap < radius:
        return False, ball
    # Normal from the post to the ball centre; a centre exactly on the post goes back.
    if gap == 0.0:
        nx = -sign
        ny = 0.0
    else:
        nx = dx / gap
        ny = dy / gap
    closing = min(vx * nx + vy * ny, 0.0)
    tangential = q[P_WALL_TANGENTIAL]
    if tangential != 1.0:
        along = (vx * -ny + vy * nx) * (1.0 - tangential)
        vx += along * ny
        vy -= along * nx
    bounce = 1.0 - rebound(q, closing)
    return True, (post_x + nx * radius, post_y + ny * radius, vx - bounce * closing * nx,
                  vy - bounce * closing * ny)


@inlined
def bounce_ball(q, ball, scored):
    """
    Reflect the ball off the walls and posts, score it in a goal.

    ``scored`` is +1 / -1 once the ball is in the opponent / own goal. Returns (whether
    the ball was reflected, ball, scored).
    """
    x, y, vx, vy = ball
    out_x = abs(x) > q[P_BALL_LIMIT_X]
    out_y = abs(y) > q[P_BALL_LIMIT_Y]
    if not (out_x or out_y):
        return False, ball, scored
    bounced = False
    tangential = q[P_WALL_TANGENTIAL]
    if out_y:
        sign = -1.0 if y < 0 else 1.0
        y = sign * (2.0 * q[P_BALL_LIMIT_Y]) - y
        vy *= rebound(q, vy)
        if tangential != 1.0:
            vx *= tangential
        bounced = True
    if not out_x:
        return bounced, (x, y, vx, vy), scored
    sign = -1.0 if x < 0 else 1.0
    in_mouth = abs(y) < q[P_GOAL_HALF_WIDTH]
    # A ball whose centre crosses the goal line inside the mouth is scored and stays in
    # the goal; elsewhere the short wall reflects it.
    if in_mouth and abs(x) >= q[P_HALF_LENGTH] and scored == 0:
        scored = -1 if sign < 0 else 1
    if scored != 0:
        return bounced, (sign * (q[P_HALF_LENGTH] + q[P_BALL_RADIUS]), y, vx * 0.0,
                         vy * 0.0), scored
    if not in_mouth:
        return True, (sign * (2.0 * q[P_BALL_LIMIT_X]) - x, y, vx * rebound(q, vx),
                      vy * tangential), scored
    post, ball = bounce_off_post(q, (x, y, vx, vy), sign)
    return bounced or post, ball, scored


# -- the period, substep-major --------------------------------------------------------------
#
# A period runs as passes over all worlds, one substep at a time: the wheels and the
# motion of every world (a loop without calls, which LLVM turns into SIMD across worlds),
# then the contacts of the few worlds whose ball is within the robot's reach or past a
# wall. The worlds do not interact, so each one gets the operations it would get alone, in
# the same order: its bits do not depend on N. The passes hand each other per-world values
# in the rows of ``scratch`` (World.arrays).
(S_TARGET_RIGHT, S_TARGET_LEFT, S_TURN_COS, S_TURN_SIN, S_COS, S_SIN, S_TURNED,
 S_CONTACT) = range(8)
SCRATCH_ROWS = 8


# The constants of a substep pass, read from the physics vector once: values, so the
# compiler need not reload them after every store to the state (which might alias them).
Substep = collections.namedtuple('Substep', (
    'h', 'accel_step', 'turn_limit', 'inverse_separation', 'robot_half', 'half_length',
    'half_width', 'decel_step', 'reach_squared', 'ball_limit_x', 'ball_limit_y'))


@inlined
def substep_constants(q):
    return Substep(q[P_H], q[P_ACCEL_STEP], q[P_TURN_LIMIT], q[P_INV_SEPARATION],
                   q[P_ROBOT_HALF], q[P_HALF_LENGTH], q[P_HALF_WIDTH], q[P_DECEL_STEP],
                   q[P_REACH_SQUARED], q[P_BALL_LIMIT_X], q[P_BALL_LIMIT_Y])


@inlined
def wheel_motion(right, left, inverse_separation):
    """(linear, angular) speed of a differential drive (recomputed: cheaper than stored)."""
    return (right + left) * 0.5, (right - left) * inverse_separation


@inlined
def limit_turn(limit, right, left):
    """Hold the turn rate to max_turn_rate, keeping the forward speed (the tyres slip)."""
    over = abs(right - left) > limit
    mean = (right + left) * 0.5
    half = 0.5 * limit if right > left else -0.5 * limit
    return (mean + half if over else right), (mean - half if over else left)


@inlined
def begin_period(heading, s, top_speed, w, command_right, command_left):
    """
    Set world w up for a period under commanded wheel speeds (World docstring).

    The commands are scaled to the top speed keeping their ratio. The heading must be
    fresh. Wheels that follow their command at once then take :func:`hold_command`.
    """
    s[S_COS, w] = heading[0, w]
    s[S_SIN, w] = heading[1, w]
    scale = max(1.0, max(abs(command_right), abs(command_left)) / top_speed)
    s[S_TARGET_RIGHT, w] = command_right / scale
    s[S_TARGET_LEFT, w] = command_left / scale
    s[S_TURNED, w] = 0.0


@kernel
def hold_commands(state, s, q):
    """Wheels that follow their command at once: keep it, and one half-turn, every substep."""
    if q[P_INSTANT] == 0.0:
        return
    for w in range(state.shape[1]):
        right, left = limit_turn(q[P_TURN_LIMIT], s[S_TARGET_RIGHT, w], s[S_TARGET_LEFT, w])
        state[V_RIGHT, w] = right
        state[V_LEFT, w] = left
        _, angular = wheel_motion(right, left, q[P_INV_SEPARATION])
        s[S_TURN_COS, w], s[S_TURN_SIN, w] = half_turn(angular * q[P_HALF_H])
        s[S_TURNED, w] = angular * q[P_PERIOD]


@inlined
def ramp_wheels(state, s, c, w):
    """
    Move world w's wheels one substep towards their targets; return (linear, angular).

    Grip-limited wheels: each wheel's ground speed moves by at most max_wheel_accel * h, on
    its own (each tyre slips at its own grip).
    """
    change = c.accel_step
    right = state[V_RIGHT, w]
    left = state[V_LEFT, w]
    # The target itself once within reach (v + (t - v) can miss t by an ulp).
    right, left = limit_turn(c.turn_limit,
                             min(max(s[S_TARGET_RIGHT, w], right - change), right + change),
                             min(max(s[S_TARGET_LEFT, w], left - change), left + change))
    state[V_RIGHT, w] = right
    state[V_LEFT, w] = left
    linear, angular = wheel_motion(right, left, c.inverse_separation)
    s[S_TURNED, w] += angular * c.h
    return linear, angular


@inlined
def move_world(state, s, c, w, linear, turn_cos, turn_sin):
    """Drive world w's robot and roll its ball one substep; mark a possible contact."""
    # The heading turns by the same angle in a substep, so its (cos, sin) is carried by
    # rotation (half a turn, the move along the mid heading, the other half).
    cos_yaw = s[S_COS, w]
    sin_yaw = s[S_SIN, w]
    mid_cos = cos_yaw * turn_cos - sin_yaw * turn_sin
    mid_sin = sin_yaw * turn_cos + cos_yaw * turn_sin
    advance = linear * c.h
    x = state[ROBOT_X, w] + advance * mid_cos
    y = state[ROBOT_Y, w] + advance * mid_sin
    cos_yaw = mid_cos * turn_cos - mid_sin * turn_sin
    sin_yaw = mid_sin * turn_cos + mid_cos * turn_sin
    s[S_COS, w] = cos_yaw
    s[S_SIN, w] = sin_yaw
    x, y = hold_robot(c.robot_half, c.half_length, c.half_width, x, y, cos_yaw, sin_yaw)
    state[ROBOT_X, w] = x
    state[ROBOT_Y, w] = y
    ball_x, ball_y, state[BALL_VX, w], state[BALL_VY, w] = roll_ball(
        c.h, c.decel_step, state[BALL_X, w], state[BALL_Y, w], state[BALL_VX, w],
        state[BALL_VY, w])
    state[BALL_X, w] = ball_x
    state[BALL_Y, w] = ball_y
    # Within the robot's circumscribed circle (push_ball's broad phase) or past a wall.
    dx = ball_x - x
    dy = ball_y - y
    contact = (dx * dx + dy * dy < c.reach_squared or abs(ball_x) > c.ball_limit_x
               or abs(ball_y) > c.ball_limit_y)
    s[S_CONTACT, w] = 1.0 if contact else 0.0


@kernel
def move_worlds(state, s, q):
    """One substep's wheels and motion of every world."""
    c = substep_constants(q)
    half_h = q[P_HALF_H]
    if q[P_INSTANT] != 0.0:
        for w in range(state.shape[1]):
            linear, _ = wheel_motion(state[V_RIGHT, w], state[V_LEFT, w], c.inverse_separation)
            move_world(state, s, c, w, linear, s[S_TURN_COS, w], s[S_TURN_SIN, w])
    elif q[P_SERIES] != 0.0:
        # Every half-turn is within the series (World.physics): no libm branch, SIMD.
        for w in range(state.shape[1]):
            linear, angular = ramp_wheels(state, s, c, w)
            turn_cos, turn_sin = series_turn(angular * half_h)
            move_world(state, s, c, w, linear, turn_cos, turn_sin)
    else:
        for w in range(state.shape[1]):
            linear, angular = ramp_wheels(state, s, c, w)
            turn_cos, turn_sin = half_turn(angular * half_h)
            move_world(state, s, c, w, linear, turn_cos, turn_sin)


@kernel
def resolve_contacts(state, scored, s, q):
    """Push balls out of robots, off walls and posts, in the worlds :func:`move_world` marked."""
    for w in range(state.shape[1]):
        if s[S_CONTACT, w] == 0.0:
            continue
        cos_yaw = s[S_COS, w]
        sin_yaw = s[S_SIN, w]
        # The wheels as move_worlds left them (contacts change them only below).
        linear, angular = wheel_motion(state[V_RIGHT, w], state[V_LEFT, w],
                                       q[P_INV_SEPARATION])
        robot = (state[ROBOT_X, w], state[ROBOT_Y, w], state[V_RIGHT, w], state[V_LEFT, w])
        ball = (state[BALL_X, w], state[BALL_Y, w], state[BALL_VX, w], state[BALL_VY, w])
        _, robot, ball = push_ball(q, robot, ball, linear, angular, cos_yaw, sin_yaw, False)
        bounced, ball, now_scored = bounce_ball(q, ball, int(scored[w]))
        if bounced:
            # A ball the robot pressed into a wall came back into the robot: the wall wins,
            # so the robot gives way instead (it cannot drive through the ball).
            touched, robot, ball = push_ball(q, robot, ball, linear, angular, cos_yaw,
                                             sin_yaw, True)
            if touched:
                x, y = hold_robot(q[P_ROBOT_HALF], q[P_HALF_LENGTH], q[P_HALF_WIDTH],
                                  robot[0], robot[1], cos_yaw, sin_yaw)
                robot = (x, y, robot[2], robot[3])
        state[ROBOT_X, w], state[ROBOT_Y, w], state[V_RIGHT, w], state[V_LEFT, w] = robot
        state[BALL_X, w], state[BALL_Y, w], state[BALL_VX, w], state[BALL_VY, w] = ball
        scored[w] = now_scored


@kernel
def advance_worlds(state, scored, heading, heading_yaw, q, s):
    """Run the substeps of the period :func:`begin_period` set up, then set the new yaws."""
    for _ in range(int(q[P_SUBSTEPS])):
        move_worlds(state, s, q)
        resolve_contacts(state, scored, s, q)
    for w in range(state.shape[1]):
        state[ROBOT_YAW, w] = wrap(state[ROBOT_YAW, w] + s[S_TURNED, w])
        fresh_heading(state, heading, heading_yaw, w)


@kernel
def first_bad_command(commands):
    """Index of the first non-finite command of (2, N) ``commands``, or -1."""
    for row in range(2):
        for w in range(commands.shape[1]):
            if not math.isfinite(commands[row, w]):
                return row * commands.shape[1] + w
    return -1


@kernel
def step_worlds(state, scored, heading, heading_yaw, p, scratch, commands):
    """
    One control period of every world under (2, N) wheel commands (right, left).

    Returns the flat index of the first non-finite command (then nothing moved), or -1.
    """
    bad = first_bad_command(commands)
    if bad >= 0:
        return bad
    refresh_headings(state, heading, heading_yaw)
    top_speed = p[P_MAX_SPEED]
    for w in range(state.shape[1]):
        begin_period(heading, scratch, top_speed, w, commands[0, w], commands[1, w])
    hold_commands(state, scratch, p)
    advance_worlds(state, scored, heading, heading_yaw, p, scratch)
    return -1


# -- random starts (World.starts) -------------------------------------------------------------

# How the rows of a start's draws become a start (world.start_draws gives the rows).
START_RANDOM, START_MOVING_BALL, START_DEFENSE = range(3)
DEFENSE_AIM = 0.75  # of the goal mouth (less the ball) the defense ball aims within


@kernel
def place_starts(start, pending, draws, scale, scenario, half_length, min_gap):
    """
    Write the starts of the worlds ``pending`` from their columns of ``draws`` x ``scale``.

    Rows: yaw, robot x, robot y, ball x, ball y, then two for the ball's velocity
    (heading and speed; defense: the aim across the goal mouth and the speed). The
    worlds whose robot and ball are closer than ``min_gap`` move to the front of
    ``pending``, in order; returns how many (they draw again).
    """
    close = 0
    for j in range(pending.size):
        w = pending[j]
        robot_x = draws[1, j] * scale[1]
        robot_y = draws[2, j] * scale[2]
        ball_x = draws[3, j] * scale[3]
        ball_y = draws[4, j] * scale[4]
        start[ROBOT_YAW, w] = draws[0, j]
        start[ROBOT_X, w] = robot_x
        start[ROBOT_Y, w] = robot_y
        start[BALL_X, w] = ball_x
        start[BALL_Y, w] = ball_y
        if scenario == START_MOVING_BALL:
            speed = draws[6, j]
            start[BALL_VX, w] = speed * math.cos(draws[5, j])
            start[BALL_VY, w] = speed * math.sin(draws[5, j])
        elif scenario == START_DEFENSE:  # rolling from the far half into the own goal
            dx = -half_length - ball_x
            dy = draws[5, j] * scale[5] * DEFENSE_AIM - ball_y
            speed = draws[6, j] / math.hypot(dx, dy)
            start[BALL_VX, w] = dx * speed
            start[BALL_VY, w] = dy * speed
        if math.hypot(ball_x - robot_x, ball_y - robot_y) < min_gap:
            pending[close] = w
            close += 1
    return close


# -- the Pulltoy law and the action mapping ---------------------------------------------------

@kernel
def pulltoy_wheels(cos_phi, sin_phi, speed):
    """
    Pulltoy law, eq. (1.2), from the unit vector (cos phi_f, sin phi_f) to the target.

    For phi_f >= 0 (target on the left, sin >= 0): in front (taper = cos|phi| - sin|phi|
    >= -1) the wheels are (1, taper), behind (-taper, -1), times ``speed`` = A V_c; a
    target on the right swaps them. At phi_f = pi (sin 0, behind) the robot turns left.
    Returns (v_right, v_left) before any wheel-speed limit.
    """
    taper = cos_phi - abs(sin_phi)
    outer = max(-taper, 1.0) * speed
    inner = max(taper, -1.0) * speed
    if sin_phi >= 0.0:
        return outer, inner
    return inner, outer


@kernel
def pulltoy_angle(phi, speed):
    """Apply the law at angle ``phi`` (rad), on its cos and sin (libm, as every kernel)."""
    return pulltoy_wheels(math.cos(phi), math.sin(phi), speed)


@kernel
def pulltoy_batch(phi, speed, right, left):
    """Apply the law at each of the angles ``phi``."""
    for i in range(phi.size):
        right[i], left[i] = pulltoy_angle(phi[i], speed[i])


@kernel
def angle_command(angle, thruster, speed, gain, separation, max_wheel_speed):
    """
    pulltoy_node's (linear.x, angular.z) for one commanded angle, in one call.

    The Pulltoy law at ``angle`` (wrapped) or, with ``thruster``, eq. (1.1) at omega =
    ``angle``; both wheels scaled to ``max_wheel_speed`` (ratio kept); the body twist.
    The same operations, in the same order, as control.pulltoy / thruster, limit_wheels and
    wheels_to_twist on arrays.
    """
    if thruster:
        turn = gain * angle * separation
        right, left = speed + turn, speed - turn
    else:
        right, left = pulltoy_angle(wrap(angle), gain * speed)
    scale = max(1.0, max(abs(right), abs(left)) / max_wheel_speed)
    right, left = right / scale, left / scale
    return (right + left) / 2.0, (right - left) / separation


@kernel
def unit_vectors(angles, out):
    """(cos, sin) rows of ``angles``, by the kernels' libm."""
    for i in range(angles.size):
        out[0, i] = math.cos(angles[i])
        out[1, i] = math.sin(angles[i])


# Action references: what an action's offset is measured from. REFERENCE_TARGET is the
# ball until it is closer to the front edge than the action's A_SWITCH distance, then the
# opponent goal (the To-Ball / To-Goal target of the paper's Ball-To-Goal).
REFERENCE_HEADING, REFERENCE_BALL, REFERENCE_GOAL, REFERENCE_TARGET = range(4)
# Columns of an action table (ActionSet.table): reference, cos and sin of the offset, the
# switch distance of REFERENCE_TARGET, and the offset itself (rad).
A_REFERENCE, A_COS, A_SIN, A_SWITCH, A_OFFSET = range(5)
ACTION_COLUMNS = 5


@kernel
def unit(x, y):
    """(x, y) / |(x, y)|; straight ahead (1, 0) for a zero vector (atan2(0, 0) = 0)."""
    length = math.sqrt(x * x + y * y)
    if length == 0.0:
        return 1.0, 0.0
    return x / length, y / length


@kernel
def action_direction(actions, action, ball_x, ball_y, goal_x, goal_y):
    """
    Return the unit vector (robot frame) of phi_f for ``action``: offset from its reference.

    (ball_x, ball_y) and (goal_x, goal_y) are the robot-frame vectors from the front edge
    centre to the ball and to the opponent goal (any length).
    """
    reference = int(actions[action, A_REFERENCE])
    offset_cos = actions[action, A_COS]
    offset_sin = actions[action, A_SIN]
    if reference == REFERENCE_HEADING:
        return offset_cos, offset_sin
    if reference == REFERENCE_BALL or (reference == REFERENCE_TARGET and not math.sqrt(
            ball_x * ball_x + ball_y * ball_y) < actions[action, A_SWITCH]):
        x, y = unit(ball_x, ball_y)
    else:
        x, y = unit(goal_x, goal_y)
    return x * offset_cos - y * offset_sin, x * offset_sin + y * offset_cos


@kernel
def action_angle(actions, action, ball_angle, ball_distance, goal_angle):
    """
    phi_f (rad) of ``action`` in one world: its offset from its reference, wrapped.

    The one-world form of ``ActionSet.angles``, on the ball's and the opponent goal's
    bearings and the ball's distance d_b (robot frame, from the front edge: observe_world).
    """
    reference = int(actions[action, A_REFERENCE])
    offset = actions[action, A_OFFSET]
    if reference == REFERENCE_HEADING:
        return offset
    if reference == REFERENCE_GOAL or (reference == REFERENCE_TARGET
                                       and ball_distance < actions[action, A_SWITCH]):
        return wrap(goal_angle + offset)
    return wrap(ball_angle + offset)


# -- observation ----------------------------------------------------------------------------

# Observation parameters (StateSpace.parameters): the front-edge offset, the opponent
# goal, the still speed squared, and the two edge lists with their lengths.
(O_ROBOT_HALF, O_GOAL_X, O_GOAL_Y, O_STILL_SQUARED, O_BALL_EDGES, O_GOAL_EDGES) = range(6)
O_EDGES = 6  # the edges start here: ball edges, then goal edges
ANGLE_BINS = 12
VELOCITY_CLASSES = 5
# The 12 bins' upper edges in the upper half-plane: 15, 45, ..., 165 deg, as unit vectors.
EDGE_DEGREES = np.array([15.0, 45.0, 75.0, 105.0, 135.0, 165.0])
EDGE_COS = np.cos(np.radians(EDGE_DEGREES))
EDGE_SIN = np.sin(np.radians(EDGE_DEGREES))


@inlined
def angle_bin(x, y):
    """
    Bin 0..11 of the direction of (x, y): 30 deg wide, bin 0 centred ahead, CCW.

    As ``floor(atan2(y, x) / 30 deg + 0.5) mod 12``, with the edge directions compared by
    cross products instead of an atan2: an angle on an edge belongs to the bin above it.
    """
    # Upper half-plane (angles in [0, pi]): the number of edges at or below the angle.
    # Lower half-plane (angles in (-pi, 0)): 12 minus the number of edges strictly below
    # the angle's magnitude. (-0.0 counts as upper, as atan2(-0.0, x > 0) = -0.0 -> bin 0.)
    # Both counts, then a select: no branch, so a loop over worlds stays SIMD.
    upper = 0
    lower = 0
    for k in range(6):
        upper += 1 if y * EDGE_COS[k] - x * EDGE_SIN[k] >= 0.0 else 0
        lower += 1 if -y * EDGE_COS[k] - x * EDGE_SIN[k] > 0.0 else 0
    return upper if y >= 0.0 else (ANGLE_BINS - lower) % ANGLE_BINS


@kernel
def angle_bins_of(x, y, bins):
    for i in range(x.size):
        bins[i] = angle_bin(x[i], y[i])


@kernel
def distance_ring(distance, o, first, count):
    """Ring k of a distance against edges o[first:first + count]: edges[k-1] <= d < edges[k]."""
    ring = 0
    for k in range(count):
        if distance >= o[first + k]:
            ring += 1
    return ring


@kernel
def distance_rings(distances, edges, rings):
    for i in range(distances.size):
        rings[i] = distance_ring(distances[i], edges, 0, edges.size)


@inlined
def velocity_class(vx, vy, line_x, line_y, still_squared):
    """
    Return the class of a ball velocity: 0 still, else against the robot->ball line.

    1 away, 2 crossing to the left, 3 towards, 4 crossing to the right.
    """
    along = vx * line_x + vy * line_y
    across = line_x * vy - line_y * vx
    if abs(along) >= abs(across):
        moving = 3 if along <= 0.0 else 1
    else:
        moving = 4 if across <= 0.0 else 2
    return moving if vx * vx + vy * vy >= still_squared else 0


@inlined
def target_vectors(state, o, w, cos_yaw, sin_yaw):
    """Vectors (world frame) from world w's front edge centre to its ball and to the goal."""
    half = o[O_ROBOT_HALF]
    front_x = state[ROBOT_X, w] + half * cos_yaw
    front_y = state[ROBOT_Y, w] + half * sin_yaw
    return (state[BALL_X, w] - front_x, state[BALL_Y, w] - front_y,
            o[O_GOAL_X] - front_x, o[O_GOAL_Y] - front_y)


@inlined
def to_robot_frame(dx, dy, cos_yaw, sin_yaw):
    """Turn a world-frame vector into the robot frame (x ahead, y to the left)."""
    return cos_yaw * dx + sin_yaw * dy, cos_yaw * dy - sin_yaw * dx


# Rows of an observation pass's float output (:func:`observe_pass`).
(OBS_BALL_DISTANCE, OBS_GOAL_DISTANCE, OBS_BALL_X, OBS_BALL_Y, OBS_GOAL_X,
 OBS_GOAL_Y) = range(6)
OBSERVED_ROWS = 6


@inlined
def ring_strides(o):
    """Index steps of one ball and one goal distance ring (the index's mixed radix)."""
    return ANGLE_BINS * (int(o[O_GOAL_EDGES]) + 1) * VELOCITY_CLASSES, VELOCITY_CLASSES


@inlined
def observe_directions(state, o, w, cos_yaw, sin_yaw):
    """
    World w's state index without its distance rings, and its distances and vectors.

    Returns (index with both rings 0, d_b, d_g, ball x, y, goal x, y): the last four are
    the robot-frame vectors to ball and goal (for the action mapping and the rewards).
    """
    ball_dx, ball_dy, goal_dx, goal_dy = target_vectors(state, o, w, cos_yaw, sin_yaw)
    ball_x, ball_y = to_robot_frame(ball_dx, ball_dy, cos_yaw, sin_yaw)
    goal_x, goal_y = to_robot_frame(goal_dx, goal_dy, cos_yaw, sin_yaw)
    index = angle_bin(ball_x, ball_y) * (int(o[O_BALL_EDGES]) + 1) * ANGLE_BINS
    index = (index + angle_bin(goal_x, goal_y)) * (int(o[O_GOAL_EDGES]) + 1)
    index = index * VELOCITY_CLASSES + velocity_class(
        state[BALL_VX, w], state[BALL_VY, w], ball_dx, ball_dy, o[O_STILL_SQUARED])
    return (index, math.sqrt(ball_dx * ball_dx + ball_dy * ball_dy),
            math.sqrt(goal_dx * goal_dx + goal_dy * goal_dy), ball_x, ball_y, goal_x, goal_y)


@kernel
def observe_world(state, o, w, cos_yaw, sin_yaw):
    """Discrete state of world w and its distances: (index, d_b, d_g, ball x, y, goal x, y)."""
    index, ball_distance, goal_distance, ball_x, ball_y, goal_x, goal_y = \
        observe_directions(state, o, w, cos_yaw, sin_yaw)
    ball_count = int(o[O_BALL_EDGES])
    ball_stride, goal_stride = ring_strides(o)
    index += ball_stride * distance_ring(ball_distance, o, O_EDGES, ball_count)
    index += goal_stride * distance_ring(goal_distance, o, O_EDGES + ball_count,
                                         int(o[O_GOAL_EDGES]))
    return index, ball_distance, goal_distance, ball_x, ball_y, goal_x, goal_y


@kernel
def observe_pass(state, heading, o, index, observed):
    """
    :func:`observe_world` of every world as passes: ``index`` (N,), ``observed`` (6, N).

    The headings must be fresh. The first pass (directions, distances) is SIMD across
    worlds; then one pass per distance edge adds its ring.
    """
    n = state.shape[1]
    for w in range(n):
        (index[w], observed[OBS_BALL_DISTANCE, w], observed[OBS_GOAL_DISTANCE, w],
         observed[OBS_BALL_X, w], observed[OBS_BALL_Y, w], observed[OBS_GOAL_X, w],
         observed[OBS_GOAL_Y, w]) = observe_directions(state, o, w, heading[0, w],
                                                       heading[1, w])
    ball_count = int(o[O_BALL_EDGES])
    ball_stride, goal_stride = ring_strides(o)
    for k in range(ball_count):
        edge = o[O_EDGES + k]
        for w in range(n):
            index[w] += ball_stride if observed[OBS_BALL_DISTANCE, w] >= edge else 0
    for k in range(int(o[O_GOAL_EDGES])):
        edge = o[O_EDGES + ball_count + k]
        for w in range(n):
            index[w] += goal_stride if observed[OBS_GOAL_DISTANCE, w] >= edge else 0


@kernel
def observe_worlds(state, heading, heading_yaw, o, index, observed, features):
    """
    Observe every world: ``index`` (N,) and ``features`` (4, N) ball angle, d_b, goal angle, d_g.

    ``observed`` (6, N) is the pass's scratch. The angles (atan2, for the API and the
    nodes) are not used by the index.
    """
    refresh_headings(state, heading, heading_yaw)
    observe_pass(state, heading, o, index, observed)
    for w in range(state.shape[1]):
        features[0, w] = math.atan2(observed[OBS_BALL_Y, w], observed[OBS_BALL_X, w])
        features[1, w] = observed[OBS_BALL_DISTANCE, w]
        features[2, w] = math.atan2(observed[OBS_GOAL_Y, w], observed[OBS_GOAL_X, w])
        features[3, w] = observed[OBS_GOAL_DISTANCE, w]


# -- rewards --------------------------------------------------------------------------------

TASK_BALL, TASK_BALL_TO_GOAL, TASK_OFFENSE, TASK_DEFENSE = range(4)
# Reward parameters (Rewards.parameters).
(R_TASK, R_CATCH, R_REACH, R_HALF_LENGTH, R_GOAL_HALF_WIDTH, R_OWN_GOAL_X, R_OWN_GOAL_Y,
 R_CRITERION_TAN, R_CRITERION_COS_SQUARED, R_TIME_LIMIT) = range(10)
REWARDS_SIZE = 10
# The reward parameters as values (see Substep): a loop that reads them stays SIMD.
Rewards = collections.namedtuple('Rewards', (
    'task', 'catch', 'reach', 'half_length', 'goal_half_width', 'own_goal_x', 'own_goal_y',
    'criterion_tan', 'criterion_cos_squared', 'time_limit'))


@inlined
def reward_constants(r):
    return Rewards(int(r[R_TASK]), r[R_CATCH], r[R_REACH], r[R_HALF_LENGTH],
                   r[R_GOAL_HALF_WIDTH], r[R_OWN_GOAL_X], r[R_OWN_GOAL_Y],
                   r[R_CRITERION_TAN], r[R_CRITERION_COS_SQUARED], int(r[R_TIME_LIMIT]))


@inlined
def reward_of(state, c, w, ball_distance, goal_distance, goal_x, goal_y, caught_before):
    """
    (reward, terminated, success, caught) of the period that led to world w's state.

    ``c`` is :func:`reward_constants`; ``goal_x``/``goal_y`` is the robot-frame vector to
    the opponent goal; ``caught_before`` the first-catch memory of the episode
    (ball_to_goal), updated by the caller from the returned ``caught``.
    """
    task = c.task
    caught = ball_distance < c.catch
    if task == TASK_BALL:
        return (1.0 if caught else 0.0), caught, caught, caught
    near = goal_distance < c.reach
    in_mouth = abs(state[BALL_Y, w]) < c.goal_half_width
    scored = in_mouth and state[BALL_X, w] >= c.half_length
    own_goal = in_mouth and state[BALL_X, w] <= -c.half_length
    if task == TASK_BALL_TO_GOAL:
        win = (caught and near) or scored
        reward = 2.0 if win else (1.0 if caught and not caught_before else 0.0)
        return reward, win or own_goal, win, caught
    if task == TASK_OFFENSE:
        # Heading within 30 deg of the direction to the goal.
        good = goal_x > 0.0 and abs(goal_y) < c.criterion_tan * goal_x
    else:
        # Angle at the ball between robot centre and own goal centre below 30 deg: the
        # cosine, squared to avoid the square roots (the dot product must be > 0).
        rx = state[ROBOT_X, w] - state[BALL_X, w]
        ry = state[ROBOT_Y, w] - state[BALL_Y, w]
        gx = c.own_goal_x - state[BALL_X, w]
        gy = c.own_goal_y - state[BALL_Y, w]
        dot = rx * gx + ry * gy
        good = dot > 0 and dot * dot > c.criterion_cos_squared * (
            rx * rx + ry * ry) * (gx * gx + gy * gy)
    if caught or scored:
        reward = 2.0 if near or scored else (1.0 if good else 0.0)
    else:
        reward = 0.0
    return reward, caught or scored or own_goal, reward >= 1.0, caught


@kernel
def rewards_worlds(state, heading, heading_yaw, o, r, distances, caught_before, out):
    """
    Rewards of every world from its state and distances (2, N: d_b, d_g).

    ``out`` (3, N) receives reward, terminated and success; ``caught_before`` (bool) is
    updated in place.
    """
    constants = reward_constants(r)
    for w in range(state.shape[1]):
        fresh_heading(state, heading, heading_yaw, w)
        goal_x = 0.0
        goal_y = 0.0
        if int(r[R_TASK]) == TASK_OFFENSE:
            _, _, goal_dx, goal_dy = target_vectors(state, o, w, heading[0, w], heading[1, w])
            goal_x, goal_y = to_robot_frame(goal_dx, goal_dy, heading[0, w], heading[1, w])
        reward, terminated, success, caught = reward_of(
            state, constants, w, distances[0, w], distances[1, w], goal_x, goal_y,
            caught_before[w])
        caught_before[w] = caught_before[w] or caught
        out[0, w] = reward
        out[1, w] = 1.0 if terminated else 0.0
        out[2, w] = 1.0 if success else 0.0


# -- actions to wheels ----------------------------------------------------------------------

@inlined
def action_wheels(state, o, w, cos_yaw, sin_yaw, actions, action, speed):
    """Pulltoy wheels (v_right, v_left) of world w under ``action`` (a row of ``actions``)."""
    ball_dx, ball_dy, goal_dx, goal_dy = target_vectors(state, o, w, cos_yaw, sin_yaw)
    ball_x, ball_y = to_robot_frame(ball_dx, ball_dy, cos_yaw, sin_yaw)
    goal_x, goal_y = to_robot_frame(goal_dx, goal_dy, cos_yaw, sin_yaw)
    cos_phi, sin_phi = action_direction(actions, action, ball_x, ball_y, goal_x, goal_y)
    return pulltoy_wheels(cos_phi, sin_phi, speed)


@kernel
def action_wheels_worlds(state, heading, heading_yaw, o, actions, chosen, speed, wheels):
    """(2, N) ``wheels`` of every world under its ``chosen`` action, as the trainer drives."""
    for w in range(state.shape[1]):
        fresh_heading(state, heading, heading_yaw, w)
        wheels[0, w], wheels[1, w] = action_wheels(state, o, w, heading[0, w], heading[1, w],
                                                   actions, chosen[w], speed)


# -- Q-learning -----------------------------------------------------------------------------
#
# The kernels read Q-values state-major, ``values[state, action]`` (S, A): the actions of
# one state are one cache line (8 doubles), where the API's action-major Q-table (A, S)
# spreads them over A lines of a table larger than the L2 cache. The step-by-step
# functions of qlearning pass the table's transpose (a view); the trainer keeps a
# state-major copy.

@kernel
def row_max(values, state_index):
    best = values[state_index, 0]
    for a in range(1, values.shape[1]):
        value = values[state_index, a]
        if value > best:
            best = value
    return best


@kernel
def greedy_action(values, state_index):
    """(first maximising action of the state's row, whether every action ties)."""
    best = values[state_index, 0]
    first = 0
    for a in range(1, values.shape[1]):
        if values[state_index, a] > best:
            best = values[state_index, a]
            first = a
    for a in range(values.shape[1]):
        if values[state_index, a] != best:
            return first, False
    return first, True


@kernel
def greedy_columns(values, states, greedy, tied):
    for i in range(states.size):
        greedy[i], tied[i] = greedy_action(values, states[i])


@kernel
def choose_actions(values, states, uniforms, random_actions, epsilon, actions):
    """Epsilon-greedy: the random action when exploring or when the whole row ties."""
    for i in range(states.size):
        greedy, tied = greedy_action(values, states[i])
        actions[i] = random_actions[i] if (uniforms[i] < epsilon or tied) else greedy


@kernel
def td_errors(values, states, actions, rewards, next_states, terminated, discount, errors):
    """TD errors of eq. (1.3) for k transitions, all from the values as they are."""
    for i in range(states.size):
        bootstrap = 0.0 if terminated[i] else row_max(values, next_states[i])
        errors[i] = rewards[i] + discount[i] * bootstrap - values[states[i], actions[i]]


@kernel
def apply_td(values, states, actions, errors, alpha, sums, counts):
    """
    Move each (s, a) by alpha times the mean TD error of its transitions (qlearning).

    ``sums`` (float) and ``counts`` (int) are zeroed scratch of the table's size; they are
    left zeroed.
    """
    width = values.shape[1]
    for i in range(states.size):
        flat = states[i] * width + actions[i]
        sums[flat] += errors[i]
        counts[flat] += 1
    for i in range(states.size):
        flat = states[i] * width + actions[i]
        if counts[flat]:
            values[states[i], actions[i]] += alpha * sums[flat] / counts[flat]
            sums[flat] = 0.0
            counts[flat] = 0


# -- the fused training step ----------------------------------------------------------------

# Rows of the trainer's per-world integer array (trainer.TrainingWorlds.ints).
(I_HELD_STATE, I_HELD_ACTION, I_STEPS, I_CAUGHT_BEFORE, I_INDEX, I_TERMINATED, I_DONE,
 I_ENDS, I_DUE, I_FINISHED_STEPS) = range(10)
INT_ROWS = 10
# Rows of its per-world float array.
(F_HELD_REWARD, F_HELD_DISCOUNT, F_RETURN, F_SUCCESS, F_ERROR, F_FINISHED_RETURN,
 F_FINISHED_SUCCESS) = range(7)
FLOAT_ROWS = 7
# Learning parameters (trainer): alpha, gamma, the law's speed (A V_c).
L_ALPHA, L_GAMMA, L_SPEED = range(3)


@inlined
def book_period(state, c, w, index, ball_distance, goal_distance, goal_x, goal_y, ints,
                floats, gamma):
    """
    Book world w's period into its rows: reward, episode end, the held decision's sum.

    Returns (reward, terminated, done, success, ends): ``ends`` when the held decision
    ends (new state ``index``, or episode end); its TD error is :func:`held_error`.
    """
    reward, terminated, success, caught = reward_of(
        state, c, w, ball_distance, goal_distance, goal_x, goal_y,
        ints[I_CAUGHT_BEFORE, w] != 0)
    ints[I_CAUGHT_BEFORE, w] = 1 if caught else ints[I_CAUGHT_BEFORE, w]
    steps = ints[I_STEPS, w] + 1
    ints[I_STEPS, w] = steps
    floats[F_RETURN, w] += reward
    done = terminated or steps >= c.time_limit
    floats[F_HELD_REWARD, w] += floats[F_HELD_DISCOUNT, w] * reward
    floats[F_HELD_DISCOUNT, w] *= gamma
    return reward, terminated, done, success, done or index != ints[I_HELD_STATE, w]


@inlined
def held_error(values, ints, floats, w, index, terminated):
    """TD error of eq. (1.3) of world w's held decision, ending in ``index``, from the values."""
    bootstrap = 0.0 if terminated else row_max(values, index)
    return (floats[F_HELD_REWARD, w] + floats[F_HELD_DISCOUNT, w] * bootstrap
            - values[ints[I_HELD_STATE, w], ints[I_HELD_ACTION, w]])


@kernel
def begin_training_period(state, heading, heading_yaw, p, scratch, ints, o, actions, speed):
    """Set every world up to drive its held action's Pulltoy wheels for a period."""
    refresh_headings(state, heading, heading_yaw)
    top_speed = p[P_MAX_SPEED]
    for w in range(state.shape[1]):
        right, left = action_wheels(state, o, w, heading[0, w], heading[1, w], actions,
                                    ints[I_HELD_ACTION, w], speed)
        begin_period(heading, scratch, top_speed, w, right, left)
    hold_commands(state, scratch, p)


@kernel
def close_training_period(state, heading, o, r, ints, floats, observed, gamma):
    """Observe and reward every world; mark the decisions that end."""
    observe_pass(state, heading, o, ints[I_INDEX], observed)
    c = reward_constants(r)
    for w in range(state.shape[1]):
        _, terminated, done, success, ends = book_period(
            state, c, w, ints[I_INDEX, w], observed[OBS_BALL_DISTANCE, w],
            observed[OBS_GOAL_DISTANCE, w], observed[OBS_GOAL_X, w], observed[OBS_GOAL_Y, w],
            ints, floats, gamma)
        floats[F_SUCCESS, w] = 1.0 if success else 0.0
        ints[I_TERMINATED, w] = 1 if terminated else 0
        ints[I_DONE, w] = 1 if done else 0
        ints[I_ENDS, w] = 1 if ends else 0


@kernel
def learn_and_restart(state, scored, heading, heading_yaw, ints, floats, values, sums,
                      counts, pool, cursor, o, alpha):
    """
    End a training period, serially: list the due worlds, update, restart the finished.

    The due worlds (the decisions that end) are listed in world order; their updates
    average duplicates, as :func:`apply_td` does; finished worlds restart from ``pool``
    columns from ``cursor`` on. Returns (due, finished, cursor), as :func:`train_step`.
    """
    due = 0
    for w in range(state.shape[1]):
        if ints[I_ENDS, w]:
            ints[I_DUE, due] = w
            due += 1
    # All TD errors from the values before this step's updates.
    for i in range(due):
        w = ints[I_DUE, i]
        floats[F_ERROR, w] = held_error(values, ints, floats, w, ints[I_INDEX, w],
                                        ints[I_TERMINATED, w] != 0)
    width = values.shape[1]
    for i in range(due):
        w = ints[I_DUE, i]
        flat = ints[I_HELD_STATE, w] * width + ints[I_HELD_ACTION, w]
        sums[flat] += floats[F_ERROR, w]
        counts[flat] += 1
    for i in range(due):
        w = ints[I_DUE, i]
        action = ints[I_HELD_ACTION, w]
        held = ints[I_HELD_STATE, w]
        flat = held * width + action
        if counts[flat]:
            values[held, action] += alpha * sums[flat] / counts[flat]
            sums[flat] = 0.0
            counts[flat] = 0
    # The finished worlds: their episodes' results, then a new start each.
    finished = 0
    for i in range(due):
        w = ints[I_DUE, i]
        if not ints[I_DONE, w]:
            continue
        floats[F_FINISHED_RETURN, finished] = floats[F_RETURN, w]
        floats[F_FINISHED_SUCCESS, finished] = floats[F_SUCCESS, w]
        ints[I_FINISHED_STEPS, finished] = ints[I_STEPS, w]
        finished += 1
        for row in range(STATE_SIZE):
            state[row, w] = pool[row, cursor]
        cursor += 1
        scored[w] = 0
        fresh_heading(state, heading, heading_yaw, w)
        ints[I_STEPS, w] = 0
        ints[I_CAUGHT_BEFORE, w] = 0
        floats[F_RETURN, w] = 0.0
        ints[I_INDEX, w] = observe_world(state, o, w, heading[0, w], heading[1, w])[0]
    return due, finished, cursor


@kernel
def train_step(state, scored, heading, heading_yaw, p, scratch, ints, floats, observed,
               values, sums, counts, pool, cursor, o, r, actions, learn):
    """
    One training period of every world (trainer docstring), up to the new decisions.

    Each world drives its held action's Pulltoy wheels for a period, is observed and
    rewarded; the decisions that end (new state index, or episode end) are learned from
    by the held-action update (TD errors from the values before the step, duplicates
    averaged: :func:`apply_td`); finished worlds restart from ``pool`` columns, from
    ``cursor`` on, in world order. Returns (due, finished, cursor): the due worlds are
    ``ints[I_DUE, :due]``, the finished episodes' return, success and steps are
    ``floats[F_FINISHED_RETURN / F_FINISHED_SUCCESS, :finished]`` and
    ``ints[I_FINISHED_STEPS, :finished]``, in world order.
    """
    begin_training_period(state, heading, heading_yaw, p, scratch, ints, o, actions,
                          learn[L_SPEED])
    advance_worlds(state, scored, heading, heading_yaw, p, scratch)
    close_training_period(state, heading, o, r, ints, floats, observed, learn[L_GAMMA])
    return learn_and_restart(state, scored, heading, heading_yaw, ints, floats, values, sums,
                             counts, pool, cursor, o, learn[L_ALPHA])


@kernel
def decide(values, ints, floats, due, uniforms, random_actions, epsilon):
    """Take new epsilon-greedy decisions for the ``due`` worlds listed in ints[I_DUE]."""
    for i in range(due):
        w = ints[I_DUE, i]
        state_index = ints[I_INDEX, w]
        greedy, tied = greedy_action(values, state_index)
        ints[I_HELD_ACTION, w] = random_actions[i] if (uniforms[i] < epsilon or tied) else greedy
        ints[I_HELD_STATE, w] = state_index
        floats[F_HELD_REWARD, w] = 0.0
        floats[F_HELD_DISCOUNT, w] = 1.0


# -- the step-by-step agent (core/agent.py) -------------------------------------------------

@kernel
def agent_step(state, heading, heading_yaw, o, r, values, ints, floats, gamma, alpha,
               starting, learning):
    """
    One period of the agent of one world (world 0): observe, reward, learn; no decision.

    ``starting``: the state begins an episode (no reward; a decision is due). Else the
    period's reward and episode end are tracked in ``ints`` / ``floats`` (the trainer's
    rows), collected into the held decision, and, with ``learning``, a decision that ends
    (new state index, or episode end) is learned from (:func:`book_period` and
    :func:`held_error`, as in :func:`train_step`). Returns
    (index, ball angle, d_b, goal angle, reward, terminated, truncated, success, due);
    ``ints[I_INDEX, 0]`` is the index, for :func:`decide`. A state with a NaN or inf
    entry changes nothing and returns index -1.
    """
    for i in range(state.shape[0]):
        if not math.isfinite(state[i, 0]):
            return -1, 0.0, 0.0, 0.0, 0.0, False, False, False, False
    fresh_heading(state, heading, heading_yaw, 0)
    index, ball_distance, goal_distance, ball_x, ball_y, goal_x, goal_y = observe_world(
        state, o, 0, heading[0, 0], heading[1, 0])
    ints[I_INDEX, 0] = index
    ball_angle = math.atan2(ball_y, ball_x)
    goal_angle = math.atan2(goal_y, goal_x)
    if starting:
        ints[I_STEPS, 0] = 0
        ints[I_CAUGHT_BEFORE, 0] = 0
        floats[F_RETURN, 0] = 0.0
        return (index, ball_angle, ball_distance, goal_angle, 0.0, False, False, False,
                True)
    reward, terminated, done, success, due = book_period(
        state, reward_constants(r), 0, index, ball_distance, goal_distance, goal_x, goal_y,
        ints, floats, gamma)
    if learning and due:
        values[ints[I_HELD_STATE, 0], ints[I_HELD_ACTION, 0]] += alpha * held_error(
            values, ints, floats, 0, index, terminated)
    return (index, ball_angle, ball_distance, goal_angle, reward, terminated,
            done and not terminated, success, due)


# Agent modes (agent.Mode): learn and explore, only act greedily, or follow the ball.
MODE_TRAIN, MODE_EVAL, MODE_PULLTOY = range(3)


@kernel
def agent_period(state, heading, heading_yaw, o, r, values, ints, floats, actions, uniform,
                 random_action, gamma, alpha, epsilon, starting, mode):
    """
    One period of the step-by-step agent (world 0): :func:`agent_step`, then its action.

    A decision that is due (MODE_TRAIN, MODE_EVAL) is taken by :func:`decide` on the
    drawn ``uniform[0]`` and ``random_action[0]`` (qlearning.select_actions' draws for one
    world), drawn before they are needed so that the step is one call. Returns (index,
    reward, terminated, truncated, success, action, angle, drew): the held action and its
    phi_f (:func:`action_angle`); action -1 and the ball's bearing in MODE_PULLTOY; action
    -1 and angle 0.0 when the episode ends; ``drew``: the draws were used, the caller
    draws the next. Index -1: a NaN or inf entry in ``state``, nothing changed.
    """
    index, ball_angle, ball_distance, goal_angle, reward, terminated, truncated, success, due = (
        agent_step(state, heading, heading_yaw, o, r, values, ints, floats, gamma, alpha,
                   starting, mode == MODE_TRAIN))
    if index < 0 or terminated or truncated:
        return index, reward, terminated, truncated, success, -1, 0.0, False
    if mode == MODE_PULLTOY:
        return index, reward, False, False, False, -1, ball_angle, False
    if due:
        ints[I_DUE, 0] = 0
        decide(values, ints, floats, 1, uniform, random_action, epsilon)
    action = ints[I_HELD_ACTION, 0]
    return (index, reward, False, False, False, action,
            action_angle(actions, action, ball_angle, ball_distance, goal_angle), due)
