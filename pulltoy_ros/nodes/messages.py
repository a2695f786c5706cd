"""
Conversions between the core's state vector and the graph's standard messages.

One place for them: the sim node publishes with these, the learner node and the bag
analysis read back with these, and in-process references replay the same round trip.
Times are int nanoseconds of sim (or wall) time.
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np

from pulltoy_ros.core.control import twist_to_wheels, wheels_to_twist
from pulltoy_ros.core.geometry import quaternion_to_yaw, yaw_to_quaternion
from pulltoy_ros.core.world import (
    BALL_VX, BALL_VY, BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, STATE_SIZE, V_LEFT,
    V_RIGHT, WorldConfig)

FIELD_FRAME = 'field'
ROBOT_FRAME = 'robot'
BALL_FRAME = 'ball'


def time_msg(nanoseconds: int) -> Time:
    """Return a builtin_interfaces/Time for ``nanoseconds``."""
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def time_ns(stamp: Time) -> int:
    """Return the int nanoseconds of a builtin_interfaces/Time."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _odometry(stamp_ns: int, child: str, x: float, y: float, yaw: float,
              msg: Odometry | None = None) -> Odometry:
    msg = Odometry() if msg is None else msg
    msg.header.stamp = time_msg(stamp_ns)
    msg.header.frame_id = FIELD_FRAME
    msg.child_frame_id = child
    msg.pose.pose.position.x = float(x)
    msg.pose.pose.position.y = float(y)
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = yaw_to_quaternion(yaw)
    return msg


def state_to_odometry(state: np.ndarray, config: WorldConfig, stamp_ns: int,
                      out: tuple[Odometry, Odometry] | None = None) -> tuple[Odometry, Odometry]:
    """
    Return ``(robot_odom, ball_odom)`` for one world's state vector (shape (9,)).

    The robot's twist is in its body frame (``linear.x`` forward, ``angular.z`` CCW); the
    ball's frame has the field's orientation, so its twist is the field velocity. ``out``
    (two messages to overwrite) spares a publisher building two new messages every step.
    """
    robot_out, ball_out = out if out is not None else (None, None)
    robot = _odometry(stamp_ns, ROBOT_FRAME, state[ROBOT_X], state[ROBOT_Y], state[ROBOT_YAW],
                      robot_out)
    linear, angular = wheels_to_twist(state[V_RIGHT], state[V_LEFT], config.wheel_separation)
    robot.twist.twist.linear.x = float(linear)
    robot.twist.twist.angular.z = float(angular)
    ball = _odometry(stamp_ns, BALL_FRAME, state[BALL_X], state[BALL_Y], 0.0, ball_out)
    ball.twist.twist.linear.x = float(state[BALL_VX])
    ball.twist.twist.linear.y = float(state[BALL_VY])
    return robot, ball


def odometry_to_state(robot: Odometry, ball: Odometry, config: WorldConfig) -> np.ndarray:
    """Inverse of :func:`state_to_odometry`: the (9,) state vector; raises on NaN/inf."""
    state = np.empty(STATE_SIZE)
    pose = robot.pose.pose
    q = pose.orientation
    state[ROBOT_X] = pose.position.x
    state[ROBOT_Y] = pose.position.y
    state[ROBOT_YAW] = quaternion_to_yaw(q.x, q.y, q.z, q.w)
    state[V_RIGHT], state[V_LEFT] = twist_to_wheels(
        robot.twist.twist.linear.x, robot.twist.twist.angular.z, config.wheel_separation)
    state[BALL_X] = ball.pose.pose.position.x
    state[BALL_Y] = ball.pose.pose.position.y
    state[BALL_VX] = ball.twist.twist.linear.x
    state[BALL_VY] = ball.twist.twist.linear.y
    if not np.isfinite(state).all():
        raise ValueError(f'odometry holds non-finite values: {state.tolist()}')
    return state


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
