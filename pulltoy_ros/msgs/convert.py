"""
Conversions between the core's state vector and the graph's standard messages.

One place for them: the sim node publishes with these, the learner node and the bag
analysis read back with these, and in-process references replay the same round trip.
Times are int nanoseconds of sim (or wall) time. The ``*_cdr`` forms give and take the
serialized bytes (:mod:`pulltoy_ros.msgs.cdr`) of the very same field values, for raw
publishers and subscriptions. :func:`reset_message` and :func:`reset_stamp` are the two
ends of the ``reset`` handshake (the sim answers, the learner reads the stamp).
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np

from pulltoy_ros.core.control import twist_to_wheels, wheels_to_twist
from pulltoy_ros.core.geometry import quaternion_to_yaw, yaw_to_quaternion
from pulltoy_ros.core.world import (
    BALL_VX, BALL_VY, BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, STATE_SIZE, V_LEFT,
    V_RIGHT, WorldConfig)
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.errors import MessageError

FIELD_FRAME = 'field'
ROBOT_FRAME = 'robot'
BALL_FRAME = 'ball'


def time_msg(nanoseconds: int) -> Time:
    """Return a builtin_interfaces/Time for ``nanoseconds``."""
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def time_ns(stamp: Time) -> int:
    """Return the int nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


# The nine Odometry fields of cdr.ODOMETRY_FIELDS: x, y, qx, qy, qz, qw, vx, vy, wz.
OdometryFields = tuple[float, float, float, float, float, float, float, float, float]
BALL_ORIENTATION = yaw_to_quaternion(0.0)  # the ball's frame has the field's orientation


def odometry_fields(state: np.ndarray, config: WorldConfig
                    ) -> tuple[OdometryFields, OdometryFields]:
    """
    Return the robot's and the ball's Odometry fields for one world's state (shape (9,)).

    The robot's twist is in its body frame (``vx`` forward, ``wz`` CCW); the ball's frame
    has the field's orientation, so its twist is the field velocity.
    """
    values = np.asarray(state, dtype=float).tolist()  # floats: the sim converts one a step
    linear, angular = wheels_to_twist(values[V_RIGHT], values[V_LEFT], config.wheel_separation)
    robot = (values[ROBOT_X], values[ROBOT_Y], *yaw_to_quaternion(values[ROBOT_YAW]), linear,
             0.0, angular)
    ball = (values[BALL_X], values[BALL_Y], *BALL_ORIENTATION, values[BALL_VX],
            values[BALL_VY], 0.0)
    return robot, ball


def _fill(msg: Odometry, stamp_ns: int, child: str, fields: OdometryFields) -> Odometry:
    msg.header.stamp = time_msg(stamp_ns)
    msg.header.frame_id = FIELD_FRAME
    msg.child_frame_id = child
    pose, twist = msg.pose.pose, msg.twist.twist
    q = pose.orientation
    (pose.position.x, pose.position.y, q.x, q.y, q.z, q.w,
     twist.linear.x, twist.linear.y, twist.angular.z) = fields
    return msg


def state_to_odometry(state: np.ndarray, config: WorldConfig, stamp_ns: int,
                      out: tuple[Odometry, Odometry] | None = None) -> tuple[Odometry, Odometry]:
    """
    Return ``(robot_odom, ball_odom)`` for one world's state vector (shape (9,)).

    See :func:`odometry_fields`. ``out`` (two messages to overwrite) spares a publisher
    building two new messages every step.
    """
    robot_out, ball_out = out if out is not None else (Odometry(), Odometry())
    robot, ball = odometry_fields(state, config)
    return (_fill(robot_out, stamp_ns, ROBOT_FRAME, robot),
            _fill(ball_out, stamp_ns, BALL_FRAME, ball))


ROBOT_ODOMETRY = cdr.OdometryLayout(FIELD_FRAME, ROBOT_FRAME)
BALL_ODOMETRY = cdr.OdometryLayout(FIELD_FRAME, BALL_FRAME)


def state_to_cdr(state: np.ndarray, config: WorldConfig, stamp_ns: int) -> tuple[bytes, bytes]:
    """Return :func:`state_to_odometry` already serialized (CDR), for ``publish(bytes)``."""
    robot, ball = odometry_fields(state, config)
    return ROBOT_ODOMETRY.encode(stamp_ns, *robot), BALL_ODOMETRY.encode(stamp_ns, *ball)


def state_from_fields(robot: OdometryFields, ball: OdometryFields,
                      config: WorldConfig) -> np.ndarray:
    """Return the (9,) state vector of two Odometry field tuples; MessageError on NaN/inf."""
    x, y, qx, qy, qz, qw, linear, _, angular = robot
    values = [0.0] * STATE_SIZE  # floats, one array at the end: the learner's every step
    values[ROBOT_X] = x
    values[ROBOT_Y] = y
    values[ROBOT_YAW] = quaternion_to_yaw(qx, qy, qz, qw)
    values[V_RIGHT], values[V_LEFT] = twist_to_wheels(linear, angular, config.wheel_separation)
    values[BALL_X] = ball[0]
    values[BALL_Y] = ball[1]
    values[BALL_VX] = ball[6]
    values[BALL_VY] = ball[7]
    if not all(map(math.isfinite, values)):
        raise MessageError(f'odometry holds non-finite values: {values}')
    return np.array(values)


def _fields_of(msg: Odometry) -> OdometryFields:
    pose, twist = msg.pose.pose, msg.twist.twist
    q = pose.orientation
    return (pose.position.x, pose.position.y, q.x, q.y, q.z, q.w,
            twist.linear.x, twist.linear.y, twist.angular.z)


def odometry_to_state(robot: Odometry, ball: Odometry, config: WorldConfig) -> np.ndarray:
    """Inverse of :func:`state_to_odometry`: the (9,) state vector; raises on NaN/inf."""
    return state_from_fields(_fields_of(robot), _fields_of(ball), config)


def cdr_to_state(robot: bytes, ball: bytes, config: WorldConfig) -> np.ndarray:
    """:func:`odometry_to_state` of two serialized Odometry; MessageError on bad data."""
    return state_from_fields(ROBOT_ODOMETRY.fields(robot), BALL_ODOMETRY.fields(ball), config)


def goal_pose(goal: tuple[float, float], stamp_ns: int) -> PoseStamped:
    """Pose of a goal mouth's centre, facing into the field (towards the centre)."""
    msg = PoseStamped()
    msg.header.stamp = time_msg(stamp_ns)
    msg.header.frame_id = FIELD_FRAME
    msg.pose.position.x = float(goal[0])
    msg.pose.position.y = float(goal[1])
    q = msg.pose.orientation
    q.x, q.y, q.z, q.w = yaw_to_quaternion(np.pi if goal[0] > 0 else 0.0)
    return msg


RESET_STAMP = 'stamp_ns='  # Trigger has no other field: the stamp goes into the message


def reset_message(episode: int, stamp_ns: int) -> str:
    """Return the sim's ``reset`` answer: the episode started and its start state's stamp."""
    return f'episode {episode} started; {RESET_STAMP}{stamp_ns}'


def reset_stamp(message: str) -> int | None:
    """Return the stamp (int ns) a :func:`reset_message` names, or None if it names none."""
    _, _, stamp = message.rpartition(RESET_STAMP)
    return int(stamp) if stamp.isdigit() else None
