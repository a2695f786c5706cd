"""
Each lockstep node's every-step work as one compiled call, message bytes in, bytes out.

The sim's odometry pair (its own frame ids, so every field sits at a fixed offset:
:class:`~pulltoy_ros.msgs.cdr.OdometryLayout`) is written by :func:`state_pair_odometry`
and read, with the finiteness and plausibility checks, by :func:`odometry_pair_state`:
bit for bit what :func:`~pulltoy_ros.msgs.convert.state_to_cdr` and
:func:`~pulltoy_ros.msgs.convert.cdr_to_state` give. On them, one call per node and step:

- sim_node: :meth:`OdometryPairEncoder.step`, the cmd_vel Twist to wheel speeds, the
  world step and the new odometry (:func:`twist_step_odometry`);
- learner_node: :meth:`OdometryPairDecoder.step`, the pair to the state and the agent's
  period, ``kernels.agent_period`` (:func:`odometry_pair_period`);
- pulltoy_node: :meth:`AngleTwister.twist_of`, the angle to the law's Twist
  (:func:`angle_twist`).

Each equals the general path it stands for, bit for bit (``test_cdr_kernels``), and
leaves any other layout and every bad value to that path, whose errors name what is
wrong. In the running graph a node's Python costs several times its loop time (cold
caches after each wake-up): one call touching a few hundred bytes replaces a dozen
touching Python objects.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

import numba
import numpy as np

from pulltoy_ros.core import kernels
from pulltoy_ros.core.agent import Agent, StepResult
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.compiled import compile_kernels
from pulltoy_ros.core.control import MAX_ANGLE
from pulltoy_ros.core.world import (
    BALL_VX, BALL_VY, BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, STATE_SIZE, V_LEFT,
    V_RIGHT, World, WorldConfig)
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.convert import BALL_ODOMETRY, odometry_fields, ROBOT_ODOMETRY
from pulltoy_ros.msgs.errors import MessageError

DECODED = 0    # the column holds the pair's state
OTHER = 1      # not the sim's layout (or cut short): decode it the general way
UNUSABLE = 2   # NaN/inf, or beyond the bounds: the general way says which
MAX_STAMP_NS = 2**31 * 1_000_000_000  # builtin_interfaces/Time: int32 seconds

# Byte offsets of the Odometry fields, from the pose (cdr.ODOMETRY_FIELDS).
_X, _Y, _QX, _QY, _QZ, _QW, _VX, _VY, _WZ = (offset for _, offset in cdr.ODOMETRY_FIELDS)


@numba.njit(inline='always', **kernels.NUMBA_OPTIONS)
def _double(data, at, bits):
    """Return the little-endian float64 at byte ``at`` of ``data`` (``bits``: uint64 scratch)."""
    value = np.uint64(0)
    for i in range(7, -1, -1):
        value = (value << np.uint64(8)) | np.uint64(data[at + i])
    bits[0] = value
    return bits.view(np.float64)[0]


@numba.njit(inline='always', **kernels.NUMBA_OPTIONS)
def _put_word(buffer, at, word):
    """Write the uint64 ``word`` little-endian at byte ``at`` of ``buffer``."""
    for i in range(8):
        buffer[at + i] = np.uint8((word >> np.uint64(8 * i)) & np.uint64(0xFF))


@numba.njit(inline='always', **kernels.NUMBA_OPTIONS)
def _put_double(buffer, at, value, bits):
    """Write ``value`` little-endian at byte ``at`` of ``buffer`` (``bits``: uint64 scratch)."""
    bits.view(np.float64)[0] = value
    _put_word(buffer, at, bits[0])


@numba.njit(inline='always', **kernels.NUMBA_OPTIONS)
def _in_layout(data, frames, pose_at):
    if len(data) < pose_at + cdr.ODOMETRY_POSE_TWIST or data[1] != cdr.CDR_LE:
        return False
    for i in range(frames.size):  # -1: a padding byte, any value
        if frames[i] >= 0 and data[cdr.ENCAPSULATION + cdr.HEADER_FRAME_ID + i] != frames[i]:
            return False
    return True


@kernels.kernel
def odometry_pair_state(robot, ball, robot_frames, ball_frames, pose_at, wheel_separation,
                        bounds, column, bits):
    """
    Decode the sim's robot and ball Odometry (``bytes``) into ``column`` (9, 1).

    ``*_frames``: the bytes between stamp and pose of each layout (int arrays, -1 for
    padding), both with the pose at ``pose_at``. Returns DECODED, OTHER or UNUSABLE (the
    column is then undefined).
    """
    if not (_in_layout(robot, robot_frames, pose_at) and _in_layout(ball, ball_frames, pose_at)):
        return OTHER
    linear = _double(robot, pose_at + _VX, bits)
    half_turn = _double(robot, pose_at + _WZ, bits) * wheel_separation / 2.0
    column[ROBOT_X, 0] = _double(robot, pose_at + _X, bits)
    column[ROBOT_Y, 0] = _double(robot, pose_at + _Y, bits)
    column[ROBOT_YAW, 0] = kernels.quaternion_yaw(
        _double(robot, pose_at + _QX, bits), _double(robot, pose_at + _QY, bits),
        _double(robot, pose_at + _QZ, bits), _double(robot, pose_at + _QW, bits))
    column[V_RIGHT, 0] = linear + half_turn
    column[V_LEFT, 0] = linear - half_turn
    column[BALL_X, 0] = _double(ball, pose_at + _X, bits)
    column[BALL_Y, 0] = _double(ball, pose_at + _Y, bits)
    column[BALL_VX, 0] = _double(ball, pose_at + _VX, bits)
    column[BALL_VY, 0] = _double(ball, pose_at + _VY, bits)
    for i in range(STATE_SIZE):
        if not (math.isfinite(column[i, 0]) and abs(column[i, 0]) <= bounds[i]):
            return UNUSABLE
    return DECODED


@kernels.kernel
def odometry_pair_period(robot, ball, robot_frames, ball_frames, pose_at, wheel_separation,
                         bounds, column, bits, heading, heading_yaw, o, r, values, ints, floats,
                         actions, uniform, random_action, gamma, alpha, epsilon, starting, mode):
    """
    Run the learner's step in one call: :func:`odometry_pair_state`, ``kernels.agent_period``.

    Returns (code, then agent_period's result): code DECODED, or OTHER / UNUSABLE, with
    nothing changed but ``column``, for the general path (OdometryPairDecoder.state's codes).
    """
    code = odometry_pair_state(robot, ball, robot_frames, ball_frames, pose_at,
                               wheel_separation, bounds, column, bits)
    if code != DECODED:
        return code, -1, 0.0, False, False, False, -1, 0.0, False
    index, reward, terminated, truncated, success, action, angle, drew = kernels.agent_period(
        column, heading, heading_yaw, o, r, values, ints, floats, actions, uniform,
        random_action, gamma, alpha, epsilon, starting, mode)
    return code, index, reward, terminated, truncated, success, action, angle, drew


@kernels.kernel
def state_pair_odometry(state, robot, ball, pose_at, sec, nanosec, wheel_separation, bits):
    """
    Write one world's ``state`` (9,) and stamp into the serialized ``robot`` and ``ball``.

    The buffers hold the layouts' messages already (frame ids, zeros, the ball's unit
    orientation): the stamp and the changing fields are all that is written.
    """
    stamp = np.uint64(sec) | (np.uint64(nanosec) << np.uint64(32))  # int32 sec, uint32 nanosec
    _put_word(robot, cdr.ENCAPSULATION, stamp)
    _put_word(ball, cdr.ENCAPSULATION, stamp)
    v_right, v_left = state[V_RIGHT], state[V_LEFT]
    half = 0.5 * state[ROBOT_YAW]
    _put_double(robot, pose_at + _X, state[ROBOT_X], bits)
    _put_double(robot, pose_at + _Y, state[ROBOT_Y], bits)
    _put_double(robot, pose_at + _QZ, math.sin(half), bits)
    _put_double(robot, pose_at + _QW, math.cos(half), bits)
    _put_double(robot, pose_at + _VX, (v_right + v_left) / 2.0, bits)
    _put_double(robot, pose_at + _WZ, (v_right - v_left) / wheel_separation, bits)
    _put_double(ball, pose_at + _X, state[BALL_X], bits)
    _put_double(ball, pose_at + _Y, state[BALL_Y], bits)
    _put_double(ball, pose_at + _VX, state[BALL_VX], bits)
    _put_double(ball, pose_at + _VY, state[BALL_VY], bits)


@kernels.kernel
def twist_step_odometry(twist, state, scored, heading, heading_yaw, physics, scratch, commands,
                        wheel_separation, robot, ball, pose_at, sec, nanosec, bits):
    """
    Run the sim's lockstep step in one call: cmd_vel to wheels, a world step, the odometry.

    ``twist``: a serialized Twist, whose linear.x and angular.z give the wheel speeds as
    ``control.twist_to_wheels`` does; world 0 steps under them (``kernels.step_worlds``) and
    its new state and stamp go into ``robot`` and ``ball`` (:func:`state_pair_odometry`).
    Returns (code, v_right, v_left): DECODED, or OTHER (not a little-endian Twist) /
    UNUSABLE (wheel speeds not finite) with nothing changed: the general path says why.
    """
    if len(twist) < cdr.ENCAPSULATION + cdr.TWIST_SIZE or twist[1] != cdr.CDR_LE:
        return OTHER, 0.0, 0.0
    linear = _double(twist, cdr.ENCAPSULATION + cdr.TWIST_LINEAR_X, bits)
    half_turn = (_double(twist, cdr.ENCAPSULATION + cdr.TWIST_ANGULAR_Z, bits)
                 * wheel_separation / 2.0)
    right, left = linear + half_turn, linear - half_turn
    if not (math.isfinite(right) and math.isfinite(left)):
        return UNUSABLE, 0.0, 0.0
    commands[0, 0] = right
    commands[1, 0] = left
    kernels.step_worlds(state, scored, heading, heading_yaw, physics, scratch, commands)
    state_pair_odometry(state[:, 0], robot, ball, pose_at, sec, nanosec, wheel_separation,
                        bits)
    return DECODED, right, left


@kernels.kernel
def angle_twist(angle, thruster, speed, gain, wheel_separation, max_wheel_speed, twist, bits):
    """
    pulltoy_node's step in one call: a serialized Float64 angle to the serialized Twist.

    ``kernels.angle_command`` of the angle (``control.angle_to_twist``) into ``twist``, a
    serialized zero Twist. Returns DECODED, or OTHER (not a little-endian Float64) /
    UNUSABLE (NaN, inf or beyond +-2 pi) with ``twist`` unchanged: the general path says why.
    """
    if len(angle) < cdr.ENCAPSULATION + 8 or angle[1] != cdr.CDR_LE:
        return OTHER
    phi = _double(angle, cdr.ENCAPSULATION, bits)
    if not abs(phi) <= MAX_ANGLE:
        return UNUSABLE
    linear, angular = kernels.angle_command(phi, thruster, speed, gain, wheel_separation,
                                            max_wheel_speed)
    _put_double(twist, cdr.ENCAPSULATION + cdr.TWIST_LINEAR_X, linear, bits)
    _put_double(twist, cdr.ENCAPSULATION + cdr.TWIST_ANGULAR_Z, angular, bits)
    return DECODED


class AngleTwister:
    """:func:`angle_twist` with its buffers: what pulltoy_node sends for an angle."""

    def __init__(self):
        self.twist = np.frombuffer(cdr.encode_twist(0.0, 0.0), dtype=np.uint8).copy()
        self.bits = np.zeros(1, dtype=np.uint64)

    def twist_of(self, angle: bytes, thruster: bool, speed: float, gain: float,
                 wheel_separation: float, max_wheel_speed: float) -> bytes | None:
        """Return the serialized Twist of a serialized angle, or None (:func:`angle_twist`)."""
        code = angle_twist(angle, thruster, speed, gain, wheel_separation, max_wheel_speed,
                           self.twist, self.bits)
        return self.twist.tobytes() if code == DECODED else None


def time_fields(stamp_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of a builtin_interfaces/Time; MessageError if ``stamp_ns`` does not fit."""
    if not 0 <= stamp_ns < MAX_STAMP_NS:
        raise MessageError(f'stamp {stamp_ns} ns does not fit a builtin_interfaces/Time')
    return stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000


class SimStep(NamedTuple):
    """A lockstep step of the sim (OdometryPairEncoder.step)."""

    wheels: tuple[float, float]  # the command's (v_right, v_left), m/s, before any limit
    robot: bytes                 # the new state's serialized robot/odom
    ball: bytes                  # and ball/odom


class OdometryPairEncoder:
    """
    :func:`~pulltoy_ros.msgs.convert.state_to_cdr` as one compiled call, for the sim's step.

    :meth:`encode` gives the same bytes (``test_cdr_kernels``) at a fraction of the cost.
    """

    def __init__(self):
        # The fields no state changes (orientations, z, covariances) as state_to_cdr sets them.
        at_rest = odometry_fields(np.zeros(STATE_SIZE), WorldConfig())
        self.buffers = tuple(np.frombuffer(layout.encode(0, *fields), dtype=np.uint8).copy()
                             for layout, fields in zip((ROBOT_ODOMETRY, BALL_ODOMETRY), at_rest))
        self.pose_at = ROBOT_ODOMETRY.pose_at
        self.bits = np.zeros(1, dtype=np.uint64)
        self.commands = np.zeros((2, 1))

    def encode(self, state: np.ndarray, stamp_ns: int,
               wheel_separation: float) -> tuple[bytes, bytes]:
        """Return the robot's and the ball's serialized Odometry of one world's (9,) state."""
        robot, ball = self.buffers
        state_pair_odometry(state, robot, ball, self.pose_at, *time_fields(stamp_ns),
                            wheel_separation, self.bits)
        return robot.tobytes(), ball.tobytes()

    def step(self, twist: bytes, world: World, stamp_ns: int) -> SimStep | None:
        """
        Step ``world`` (N = 1) on a serialized cmd_vel; the new state's odometry at ``stamp_ns``.

        One compiled call (:func:`twist_step_odometry`); None, with nothing changed, for a
        message that is not a usable Twist (the general path says why).
        """
        robot, ball = self.buffers
        code, right, left = twist_step_odometry(
            twist, *world.arrays, self.commands, world.config.wheel_separation, robot, ball,
            self.pose_at, *time_fields(stamp_ns), self.bits)
        if code != DECODED:
            return None
        return SimStep((right, left), robot.tobytes(), ball.tobytes())


class OdometryPairDecoder:
    """
    :func:`odometry_pair_state` for the sim's robot and ball layouts, with its buffers.

    :meth:`state` returns the (9, 1) column it owns (overwritten by the next call), or
    None where the general path must decode (another layout) or explain (bad values).
    """

    def __init__(self, wheel_separation: float, bounds, robot: cdr.OdometryLayout = ROBOT_ODOMETRY,
                 ball: cdr.OdometryLayout = BALL_ODOMETRY):
        if robot.pose_at != ball.pose_at:
            raise ValueError('the robot and ball layouts must put the pose at the same offset')
        self.frames = tuple(np.where(np.frombuffer(layout.significant, dtype=np.uint8) > 0,
                                     np.frombuffer(layout.frames, dtype=np.uint8).astype(np.int16),
                                     -1)
                            for layout in (robot, ball))
        self.pose_at = robot.pose_at
        self.wheel_separation = float(wheel_separation)
        self.bounds = np.array(bounds, dtype=float)
        self.column = np.zeros((STATE_SIZE, 1))
        self.bits = np.zeros(1, dtype=np.uint64)
        # What odometry_pair_state takes after the two messages.
        self.arguments = (*self.frames, self.pose_at, self.wheel_separation, self.bounds,
                          self.column, self.bits)

    def state(self, robot: bytes, ball: bytes) -> np.ndarray | None:
        """Return the pair's state column, or None (see the class docstring)."""
        code = odometry_pair_state(robot, ball, *self.arguments)
        return self.column if code == DECODED else None

    def step(self, robot: bytes, ball: bytes, agent: Agent) -> StepResult | None:
        """``agent.step`` of the pair's state, decoded in the same call; None as :meth:`state`."""
        period = odometry_pair_period(robot, ball, *self.arguments, *agent.period_arguments())
        return agent.book(period[1:]) if period[0] == DECODED else None


def compile_all_kernels(log: Callable[[str], None] | None = None) -> float:
    """:func:`~pulltoy_ros.core.compiled.compile_kernels` of the core's kernels and these."""
    return compile_kernels(log, also=(call_every_kernel,))


def call_every_kernel() -> None:
    """Compile (or load) this module's kernels on inputs of the run-time types."""
    AngleTwister().twist_of(cdr.encode_float64(0.0), False, 1.0, 1.0, 0.1, 1.0)
    encoder = OdometryPairEncoder()
    encoder.encode(np.zeros((STATE_SIZE, 1))[:, 0], 0, 0.1)
    encoder.step(cdr.encode_twist(0.0, 0.0), World(WorldConfig()), 0)
    data = ROBOT_ODOMETRY.encode(0, *[0.0] * len(cdr.ODOMETRY_FIELDS))
    decoder = OdometryPairDecoder(0.1, np.ones(STATE_SIZE), ROBOT_ODOMETRY, ROBOT_ODOMETRY)
    decoder.state(data, data)
    decoder.step(data, data, Agent(LearnerArgs(init='zero')))
