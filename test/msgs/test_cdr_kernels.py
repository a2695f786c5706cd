"""The compiled encoding and decoding give the bytes and states of the general path."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
import numpy as np
from pulltoy_ros.core.world import STATE_SIZE, WorldConfig
from pulltoy_ros.msgs.cdr_kernels import MAX_STAMP_NS, OdometryPairDecoder, OdometryPairEncoder
from pulltoy_ros.msgs.convert import cdr_to_state, state_to_cdr, state_to_odometry
from pulltoy_ros.msgs.errors import MessageError
import pytest
from rclpy.serialization import serialize_message

CONFIG = WorldConfig()
BOUNDS = (2.0, 2.0, math.inf, 5.0, 5.0, 2.0, 2.0, 5.0, 5.0)
# One world's state within BOUNDS, its yaw anywhere in (-pi, pi].
states = st.builds(lambda values, yaw: np.array([*values[:2], yaw, *values[2:]]),
                   st.lists(st.floats(-1.9, 1.9), min_size=STATE_SIZE - 1,
                            max_size=STATE_SIZE - 1), st.floats(-math.pi, math.pi))
stamps = st.integers(0, MAX_STAMP_NS - 1)


@settings(max_examples=300, deadline=None)
@given(states, stamps)
def test_the_sims_pair_decodes_as_cdr_to_state_does(state, stamp):
    robot, ball = state_to_cdr(state, CONFIG, stamp)
    decoded = OdometryPairDecoder(CONFIG.wheel_separation, BOUNDS).state(robot, ball)
    assert decoded is not None and decoded.shape == (STATE_SIZE, 1)
    assert decoded[:, 0].tobytes() == cdr_to_state(robot, ball, CONFIG).tobytes()


def test_messages_from_rclpy_with_the_sims_frames_take_the_compiled_path():
    state = np.array([0.3, -0.2, 2.5, 0.4, -0.1, 0.5, 0.25, 0.1, -0.05])
    robot, ball = (serialize_message(m) for m in state_to_odometry(state, CONFIG, 7))
    decoded = OdometryPairDecoder(CONFIG.wheel_separation, BOUNDS).state(robot, ball)
    assert decoded[:, 0].tobytes() == cdr_to_state(robot, ball, CONFIG).tobytes()


def test_anything_else_is_left_to_the_general_path():
    decoder = OdometryPairDecoder(CONFIG.wheel_separation, BOUNDS)
    state = np.array([0.3, -0.2, 2.5, 0.4, -0.1, 0.5, 0.25, 0.1, -0.05])
    robot, ball = state_to_cdr(state, CONFIG, 7)
    assert decoder.state(robot, ball) is not None
    other = Odometry()
    other.header.frame_id, other.child_frame_id = 'field', 'base_link'
    unusable = []
    for column, value in ((0, math.nan), (5, math.inf), (1, 2.5), (7, -6.0)):
        bad = state.copy()
        bad[column] = value
        unusable.append(state_to_cdr(bad, CONFIG, 7))
    for pair in [(serialize_message(other), ball), (robot, robot), (ball, ball),
                 (robot[:-8], ball), (robot, b'\0\0' + ball[2:]), (b'', b''), *unusable]:
        assert decoder.state(*pair) is None, pair


@settings(max_examples=300, deadline=None)
@given(states, stamps)
def test_the_sims_encoding_gives_the_bytes_of_state_to_cdr(state, stamp):
    encoded = OdometryPairEncoder().encode(state, stamp, CONFIG.wheel_separation)
    assert encoded == state_to_cdr(state, CONFIG, stamp)


def test_a_stamp_beyond_builtin_time_is_refused():
    for stamp in (-1, MAX_STAMP_NS):
        with pytest.raises(MessageError, match='does not fit'):
            OdometryPairEncoder().encode(np.zeros(STATE_SIZE), stamp, CONFIG.wheel_separation)
