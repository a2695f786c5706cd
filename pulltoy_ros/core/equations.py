"""
The reference: the world step, the control laws, the state index, the rewards and eq. (1.3).

This module is what a reader checks against the paper (eq. 1.1-1.3) and the
:class:`~pulltoy_ros.core.world.World` docstring: plain scalar Python on one world, with the
``math`` module, written the way the equations read. :mod:`pulltoy_ros.core.kernels` is the
fast path that production runs (numba loops over N worlds); nothing in the package imports
this module. ``test/core/test_equations.py`` pins the two together: single control periods
from many random and hand-placed states of every robot profile, short trajectories, the
state index, the rewards and the Q updates agree, and a perturbed constant makes them
disagree.

What each reference function stands for in the fast path:

- :func:`step`: ``kernels.step_worlds`` (``begin_period``, then per substep
  ``move_worlds`` over every world and ``resolve_contacts`` for the worlds near a contact).
  The kernel carries the heading's (cos, sin) across substeps by rotation through a
  half-turn taken from its Taylor series (``half_turn``), one for the whole period when the
  wheels follow their command at once; here each substep takes ``cos`` and ``sin`` of its
  own mid heading. The kernel
  skips the contact test outside the robot's circumscribed circle (a broad phase) and has
  a separate branch for the rigid robot; here every contact runs the one impulse formula,
  which gives the same reflection for a rigid robot (mass ratio 0, no friction, no
  slide-to-roll). The kernel reads derived constants from ``World.physics``; here they
  come from the :class:`~pulltoy_ros.core.world.WorldConfig`.
- :func:`pulltoy`: ``kernels.pulltoy_wheels``, which takes (cos phi_f, sin phi_f) and one
  ``max``-formula for both halves; here the two cases of eq. (1.2) on the angle.
- :func:`state_index`: ``kernels.observe_world``, whose angle bins compare the robot-frame
  vector with the bins' edge directions and whose velocity classes compare dot and cross
  products; here ``atan2`` and ``floor`` of angle / bin width.
- :func:`reward`: ``kernels.reward_of``, whose angle criteria compare a tangent and a
  squared cosine; here the angles themselves.
- :func:`td_update`: ``kernels.td_errors`` and ``kernels.apply_td``, which group the
  transitions by (s, a) in flat scratch arrays; here a dictionary in world order.

Angles are radians, counter-clockwise positive (REP 103); the state is the 9 values of a
``World.state`` column.
"""

from __future__ import annotations

import math

from pulltoy_ros.core.discretize import StateSpace
from pulltoy_ros.core.kernels import ANGLE_BINS
from pulltoy_ros.core.tasks import CRITERION_ANGLE, Rewards, Task
from pulltoy_ros.core.world import WorldConfig


def wrap(angle: float) -> float:
    """Angle in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


def clip(value: float, low: float, high: float) -> float:
    """Value held to [low, high]."""
    return max(low, min(value, high))


# -- the world step -------------------------------------------------------------------------

def rebound(c: WorldConfig, normal_speed: float) -> float:
    """Factor of a ball's normal speed off a wall or post: -restitution, 0 below the minimum."""
    if abs(normal_speed) < c.bounce_min_speed:
        return 0.0
    return -c.wall_restitution


def hold_robot(c: WorldConfig, x: float, y: float, heading: float) -> tuple[float, float]:
    """Keep the square robot inside the walls: its half-extent along x and y at ``heading``."""
    extent = c.robot_half_size * (abs(math.cos(heading)) + abs(math.sin(heading)))
    return (clip(x, -(c.half_length - extent), c.half_length - extent),
            clip(y, -(c.half_width - extent), c.half_width - extent))


def roll_ball(c: WorldConfig, ball, h: float):
    """Move the ball for ``h`` s; rolling friction slows it by ball_deceleration, to a stop."""
    x, y, vx, vy = ball
    speed = math.hypot(vx, vy)
    if speed == 0.0:
        return ball
    slower = max(speed - c.ball_deceleration * h, 0.0)
    return x + vx * h, y + vy * h, vx * slower / speed, vy * slower / speed


def contact(c: WorldConfig, robot, ball, heading: float, linear: float, angular: float,
            robot_gives_way: bool):
    """
    Resolve an overlap of ball and robot: separate them, then the contact impulse.

    Returns (touched, robot, ball); robot = (x, y, v_right, v_left), ball = (x, y, vx, vy).
    The ball moves out of the robot, or, with ``robot_gives_way`` (a ball against a wall),
    the robot moves back instead. The impulse (World docstring) stops the closing speed
    (times 1 + robot_restitution), shared by the ball and the robot's inverse masses at
    the contact point (the robot along its heading and in yaw, with yaw inertia
    M (L/2)^2); friction up to robot_friction times it acts against the slip; the ball
    keeps 1 / (1 + I/(m r^2)) of its velocity change once rolling again, and the robot's
    wheels lose the opposite impulse.
    """
    robot_x, robot_y, v_right, v_left = robot
    ball_x, ball_y, ball_vx, ball_vy = ball
    half = c.robot_half_size
    radius = c.ball_radius
    cos_yaw, sin_yaw = math.cos(heading), math.sin(heading)
    # The ball centre in the robot frame, and the robot's nearest surface point to it.
    along = cos_yaw * (ball_x - robot_x) + sin_yaw * (ball_y - robot_y)
    across = cos_yaw * (ball_y - robot_y) - sin_yaw * (ball_x - robot_x)
    surface_along = clip(along, -half, half)
    surface_across = clip(across, -half, half)
    gap = math.hypot(along - surface_along, across - surface_across)
    if not gap < radius:
        return False, robot, ball
    if gap > 1e-12:
        normal_along = (along - surface_along) / gap
        normal_across = (across - surface_across) / gap
    elif abs(along) > abs(across):  # centre inside the square: out through the nearer face
        normal_along, normal_across = (-1.0 if along < 0 else 1.0), 0.0
        surface_along = normal_along * half
    else:
        normal_along, normal_across = 0.0, (-1.0 if across < 0 else 1.0)
        surface_across = normal_across * half
    # Contact point from the robot centre, the normal and the tangent, in the world frame.
    rx = cos_yaw * surface_along - sin_yaw * surface_across
    ry = sin_yaw * surface_along + cos_yaw * surface_across
    nx = cos_yaw * normal_along - sin_yaw * normal_across
    ny = sin_yaw * normal_along + cos_yaw * normal_across
    tx, ty = -ny, nx
    touching_x = robot_x + rx + radius * nx
    touching_y = robot_y + ry + radius * ny
    if robot_gives_way:
        robot_x -= touching_x - ball_x
        robot_y -= touching_y - ball_y
    else:
        ball_x, ball_y = touching_x, touching_y
    # Ball velocity relative to the robot's surface point (v + w x r).
    relative_x = ball_vx - (linear * cos_yaw - angular * ry)
    relative_y = ball_vy - (linear * sin_yaw + angular * rx)
    closing = relative_x * nx + relative_y * ny
    slip = relative_x * tx + relative_y * ty

    movable = not (c.instant_wheels or math.isinf(c.robot_mass))
    mass_ratio = c.ball_mass / c.robot_mass if movable else 0.0
    arm = c.wheel_separation / 2.0  # yaw inertia M arm^2

    def robot_response(dx, dy, ex, ey):
        """Velocity along e of the robot's contact point per unit ball-velocity impulse d."""
        forward = (dx * cos_yaw + dy * sin_yaw) * (ex * cos_yaw + ey * sin_yaw)
        turn = (rx * dy - ry * dx) * (rx * ey - ry * ex) / arm**2
        return mass_ratio * (forward + turn)

    ball_tangent = math.inf if c.ball_inertia_ratio == 0 else 1.0 + 1.0 / c.ball_inertia_ratio
    normal_mass = 1.0 + robot_response(nx, ny, nx, ny)
    tangent_mass = ball_tangent + robot_response(tx, ty, tx, ty)
    coupling = robot_response(nx, ny, tx, ty)
    push = max(-closing, 0.0) * (1.0 + c.robot_restitution) / normal_mass
    grip = c.robot_friction * push
    slide = clip(-(slip + push * coupling) / tangent_mass, -grip, grip)
    dvx = push * nx + slide * tx
    dvy = push * ny + slide * ty
    rolls = 1.0 / (1.0 + c.ball_inertia_ratio)
    ball_vx += rolls * dvx
    ball_vy += rolls * dvy
    if movable:
        forward_loss = mass_ratio * (dvx * cos_yaw + dvy * sin_yaw)
        turn_loss = mass_ratio * (rx * dvy - ry * dvx) / arm**2  # rad/s
        top = c.max_wheel_speed
        v_right = clip(v_right - (forward_loss + turn_loss * arm), -top, top)
        v_left = clip(v_left - (forward_loss - turn_loss * arm), -top, top)
    return True, (robot_x, robot_y, v_right, v_left), (ball_x, ball_y, ball_vx, ball_vy)


def bounce_off_post(c: WorldConfig, ball, side: float):
    """
    Bounce a ball in a goal mouth, short of the line, off the nearer post.

    The posts are the short walls' ends, points at (side * half_length, +-goal_width / 2).
    Returns (bounced, ball).
    """
    x, y, vx, vy = ball
    post_x = side * c.half_length
    post_y = -c.goal_width / 2 if y < 0 else c.goal_width / 2
    gap = math.hypot(x - post_x, y - post_y)
    if not gap < c.ball_radius:
        return False, ball
    if gap == 0.0:  # centre on the post: back into the field
        nx, ny = -side, 0.0
    else:
        nx, ny = (x - post_x) / gap, (y - post_y) / gap
    normal_speed = vx * nx + vy * ny
    tangent_speed = (vy * nx - vx * ny) * c.wall_tangential_restitution
    if normal_speed < 0:
        normal_speed *= rebound(c, normal_speed)
    return True, (post_x + c.ball_radius * nx, post_y + c.ball_radius * ny,
                  normal_speed * nx - tangent_speed * ny, normal_speed * ny + tangent_speed * nx)


def bounce_ball(c: WorldConfig, ball, scored: int):
    """
    Reflect the ball off the walls and posts, or score it.

    A ball whose centre crosses a goal line inside the mouth is scored (+1 the opponent
    goal, -1 the own goal) and stays, still, in the goal. Returns (bounced, ball, scored).
    """
    x, y, vx, vy = ball
    limit_x = c.half_length - c.ball_radius
    limit_y = c.half_width - c.ball_radius
    bounced = False
    if abs(y) > limit_y:  # a long wall: mirror the overshoot
        y = math.copysign(2.0 * limit_y, y) - y
        vy *= rebound(c, vy)
        vx *= c.wall_tangential_restitution
        bounced = True
    if not abs(x) > limit_x:
        return bounced, (x, y, vx, vy), scored
    side = -1.0 if x < 0 else 1.0
    in_mouth = abs(y) < c.goal_width / 2
    if in_mouth and abs(x) >= c.half_length and scored == 0:
        scored = int(side)
    if scored != 0:
        return bounced, (side * (c.half_length + c.ball_radius), y, 0.0, 0.0), scored
    if not in_mouth:  # a short wall beside the goal
        return True, (side * 2.0 * limit_x - x, y, vx * rebound(c, vx),
                      vy * c.wall_tangential_restitution), scored
    post, ball = bounce_off_post(c, (x, y, vx, vy), side)
    return bounced or post, ball, scored


def step(c: WorldConfig, state, command_right: float, command_left: float, scored: int = 0):
    """
    One control period of one world under commanded wheel speeds (m/s).

    ``state`` is the 9 values of a World.state column, ``scored`` the world's score event
    so far (0, +1, -1). Returns (state, scored) after the period.
    """
    x, y, yaw, v_right, v_left, ball_x, ball_y, ball_vx, ball_vy = state
    # Scale both commands to the top speed, keeping their ratio (the law's curvature).
    scale = max(1.0, abs(command_right) / c.max_wheel_speed,
                abs(command_left) / c.max_wheel_speed)
    target_right = command_right / scale
    target_left = command_left / scale
    h = c.control_period / c.substeps
    max_change = c.max_wheel_accel * h  # inf: instant wheels
    turn_limit = c.max_turn_rate * c.wheel_separation  # on v_right - v_left; inf: none
    heading = yaw
    robot = (x, y, v_right, v_left)
    ball = (ball_x, ball_y, ball_vx, ball_vy)
    for _ in range(c.substeps):
        x, y, v_right, v_left = robot
        # Each wheel's ground speed moves towards its target by at most max_wheel_accel * h.
        v_right = clip(target_right, v_right - max_change, v_right + max_change)
        v_left = clip(target_left, v_left - max_change, v_left + max_change)
        # Spinning faster than max_turn_rate the tyres slip: the speeds close on their mean.
        if abs(v_right - v_left) > turn_limit:
            mean = (v_right + v_left) / 2.0
            half_difference = math.copysign(turn_limit / 2.0, v_right - v_left)
            v_right, v_left = mean + half_difference, mean - half_difference
        linear = (v_right + v_left) / 2.0
        angular = (v_right - v_left) / c.wheel_separation
        # The substep's arc length along the heading of its middle (its chord's direction).
        mid_heading = heading + angular * h / 2.0
        x += linear * h * math.cos(mid_heading)
        y += linear * h * math.sin(mid_heading)
        heading += angular * h
        x, y = hold_robot(c, x, y, heading)
        robot = (x, y, v_right, v_left)
        ball = roll_ball(c, ball, h)
        _, robot, ball = contact(c, robot, ball, heading, linear, angular, False)
        bounced, ball, scored = bounce_ball(c, ball, scored)
        if bounced:
            # A ball the robot pressed into a wall came back into it: the robot gives way.
            touched, robot, ball = contact(c, robot, ball, heading, linear, angular, True)
            if touched:
                robot = (*hold_robot(c, robot[0], robot[1], heading), robot[2], robot[3])
    x, y, v_right, v_left = robot
    return (x, y, wrap(heading), v_right, v_left, *ball), scored


# -- the control laws -----------------------------------------------------------------------

def pulltoy(phi_f: float, v_c: float, gain: float) -> tuple[float, float]:
    """
    Pulltoy law, eq. (1.2): (V_r, V_l) pulling the robot by its front edge.

    For 0 <= phi_f < pi/2: V_r = A V_c, V_l = A V_c (cos phi_f - sin phi_f); for
    pi/2 <= phi_f <= pi: V_r = -A V_c (cos phi_f - sin phi_f), V_l = -A V_c; a negative
    phi_f mirrors the robot (right and left swap, at |phi_f|).
    """
    phi = wrap(phi_f)
    magnitude = abs(phi)
    taper = math.cos(magnitude) - math.sin(magnitude)
    if magnitude < math.pi / 2:
        outer, inner = gain * v_c, gain * v_c * taper
    else:
        outer, inner = -gain * v_c * taper, -gain * v_c
    return (outer, inner) if phi >= 0 else (inner, outer)


def thruster(omega: float, v_c: float, gain: float, wheel_base: float) -> tuple[float, float]:
    """Thruster law, eq. (1.1): V_r = V_c + A omega L, V_l = V_c - A omega L."""
    return v_c + gain * omega * wheel_base, v_c - gain * omega * wheel_base


# -- the observation and the rewards --------------------------------------------------------

def front(c: WorldConfig, state) -> tuple[float, float]:
    """Centre of the robot's front edge."""
    x, y, yaw = state[:3]
    return x + c.robot_half_size * math.cos(yaw), y + c.robot_half_size * math.sin(yaw)


def seen_from_front(c: WorldConfig, state, target_x: float, target_y: float):
    """(angle relative to the heading, distance) of a target from the front edge centre."""
    front_x, front_y = front(c, state)
    angle = wrap(math.atan2(target_y - front_y, target_x - front_x) - state[2])
    return angle, math.hypot(target_x - front_x, target_y - front_y)


def angle_bin(angle: float) -> int:
    """Bin 0..11 of an angle: 30 deg wide, bin 0 centred straight ahead, counter-clockwise."""
    return math.floor(angle / (2.0 * math.pi / ANGLE_BINS) + 0.5) % ANGLE_BINS


def distance_ring(distance: float, edges) -> int:
    """Ring k of a distance: edges[k-1] <= distance < edges[k]."""
    return sum(1 for edge in edges if distance >= edge)


def velocity_class(space: StateSpace, state) -> int:
    """0 still; else the ball velocity against the robot->ball line, in 90 deg sectors."""
    ball_x, ball_y, ball_vx, ball_vy = state[5:]
    if math.hypot(ball_vx, ball_vy) < space.still_speed:
        return 0
    front_x, front_y = front(space.world, state)
    line = math.atan2(ball_y - front_y, ball_x - front_x)
    relative = wrap(math.atan2(ball_vy, ball_vx) - line)
    sector = math.floor(relative / (math.pi / 2) + 0.5) % 4  # away, left, towards, right
    return 1 + sector


def state_index(space: StateSpace, state) -> int:
    """
    Discrete state of an observation (discretize docstring): the five digits, mixed radix.

    Ball angle, ball distance, goal angle, goal distance, ball velocity, most significant
    first.
    """
    ball_angle, ball_distance = seen_from_front(space.world, state, state[5], state[6])
    goal_angle, goal_distance = seen_from_front(space.world, state, *space.world.opponent_goal)
    digits = (angle_bin(ball_angle), distance_ring(ball_distance, space.ball_edges),
              angle_bin(goal_angle), distance_ring(goal_distance, space.goal_edges),
              velocity_class(space, state))
    index = 0
    for digit, size in zip(digits, space.shape):
        index = index * size + digit
    return index


def reward(rules: Rewards, state, caught_before: bool):
    """
    (reward, terminated, success, caught) of the period that led to ``state`` (tasks docstring).

    ``caught_before`` is whether the ball was caught earlier in the episode (ball_to_goal
    pays the first catch only).
    """
    c = rules.world
    x, y, _, _, _, ball_x, ball_y, _, _ = state
    _, ball_distance = seen_from_front(c, state, ball_x, ball_y)
    goal_angle, goal_distance = seen_from_front(c, state, *c.opponent_goal)
    caught = ball_distance < c.catch_distance
    near = goal_distance < rules.goal_reach
    in_mouth = abs(ball_y) < c.goal_width / 2
    scored = in_mouth and ball_x >= c.half_length
    own_goal = in_mouth and ball_x <= -c.half_length
    if rules.task is Task.BALL:
        return float(caught), caught, caught, caught
    if rules.task is Task.BALL_TO_GOAL:
        win = (caught and near) or scored
        first_catch = caught and not caught_before
        return 2.0 if win else float(first_catch), win or own_goal, win, caught
    if rules.task is Task.OFFENSE:
        good = abs(goal_angle) < CRITERION_ANGLE  # heading towards the opponent goal
    else:
        # Angle at the ball between the robot centre and the own goal centre.
        own_x, own_y = c.own_goal
        to_robot = math.atan2(y - ball_y, x - ball_x)
        to_own_goal = math.atan2(own_y - ball_y, own_x - ball_x)
        good = abs(wrap(to_robot - to_own_goal)) < CRITERION_ANGLE
    value = (2.0 if near or scored else float(good)) if caught or scored else 0.0
    return value, caught or scored or own_goal, value >= 1.0, caught


# -- Q-learning, eq. (1.3) ------------------------------------------------------------------

def td_error(table, s: int, a: int, r: float, next_s: int, done: bool, gamma: float) -> float:
    """TD error r + gamma max_a' Q(s', a') (1 - done) - Q(s, a) of an action-major Q[a, s]."""
    best_next = max(table[action][next_s] for action in range(len(table)))
    return r + gamma * (0.0 if done else best_next) - table[a][s]


def q_update(table, s: int, a: int, r: float, next_s: int, done: bool, alpha: float,
             gamma: float) -> None:
    """One transition, in place: Q(s, a) += alpha (r + gamma max Q(s', .) (1 - done) - Q(s, a))."""
    table[a][s] += alpha * td_error(table, s, a, r, next_s, done, gamma)


def td_update(table, transitions, alpha: float) -> None:
    """
    Apply a batch of transitions (s, a, r, s', done, gamma), in world order, in place.

    Every TD error comes from the table before the batch; an (s, a) that several
    transitions share moves once, by alpha times the mean of their errors (qlearning
    docstring).
    """
    errors: dict[tuple[int, int], list[float]] = {}
    for s, a, r, next_s, done, gamma in transitions:
        errors.setdefault((s, a), []).append(td_error(table, s, a, r, next_s, done, gamma))
    for (s, a), shared in errors.items():
        table[a][s] += alpha * sum(shared) / len(shared)
