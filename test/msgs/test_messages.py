from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Twist
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
import numpy as np
from pulltoy_ros.core.world import World, WorldConfig
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.convert import (
    cdr_to_state, odometry_to_state, state_to_cdr, state_to_odometry)
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64

CONFIG = WorldConfig()
STAMP_NS = 12_345_678_901


def moved_state() -> np.ndarray:
    world = World(CONFIG)
    world.reset(np.random.default_rng(4))
    world.state[7:9, 0] = 0.3, -0.2  # a rolling ball: every field is non-zero
    world.step(0.9, 0.4)
    return world.state[:, 0].copy()


def test_raw_odometry_deserializes_to_the_messages_the_sim_would_build():
    state = moved_state()
    for built, raw in zip(state_to_odometry(state, CONFIG, STAMP_NS),
                          state_to_cdr(state, CONFIG, STAMP_NS)):
        assert deserialize_message(raw, Odometry) == built


def test_raw_and_message_round_trips_give_the_same_state_bit_for_bit():
    state = moved_state()
    robot, ball = state_to_odometry(state, CONFIG, STAMP_NS)
    from_messages = odometry_to_state(robot, ball, CONFIG)
    from_raw = cdr_to_state(*state_to_cdr(state, CONFIG, STAMP_NS), CONFIG)
    from_serialized = cdr_to_state(serialize_message(robot), serialize_message(ball), CONFIG)
    assert from_messages.tobytes() == from_raw.tobytes() == from_serialized.tobytes()
    assert cdr.odometry_stamp(serialize_message(robot)) == STAMP_NS


def test_decoding_reads_any_frame_ids():
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = 'a_much_longer_frame', 'x'
    msg.pose.pose.position.x, msg.twist.twist.angular.z = 0.25, -1.5
    fields = cdr.decode_odometry(serialize_message(msg))
    assert fields[0] == 0.25 and fields[8] == -1.5


def test_cut_short_or_foreign_odometry_is_refused_as_value_error():
    robot, ball = state_to_cdr(moved_state(), CONFIG, STAMP_NS)
    with pytest.raises(ValueError, match='cut short'):
        cdr_to_state(robot[:400], ball, CONFIG)
    with pytest.raises(ValueError, match='little-endian'):
        cdr_to_state(robot, b'\x00\x00' + ball[2:], CONFIG)


def test_small_messages_round_trip_through_rclpy():
    assert deserialize_message(cdr.encode_float64(-0.75), Float64).data == -0.75
    assert cdr.decode_float64(serialize_message(Float64(data=2.5))) == 2.5
    twist = deserialize_message(cdr.encode_twist(0.5, -3.0), Twist)
    assert (twist.linear.x, twist.angular.z) == (0.5, -3.0)
    assert cdr.decode_twist(serialize_message(twist)) == (0.5, -3.0)


def test_a_layout_reads_other_frame_ids_as_the_general_decoder_does():
    layout = cdr.OdometryLayout('field', 'robot')
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = 'map', 'base_link'
    msg.pose.pose.position.y, msg.twist.twist.linear.x = -0.5, 0.75
    data = serialize_message(msg)
    assert layout.fields(data) == cdr.decode_odometry(data)
    ours = layout.encode(STAMP_NS, *range(1, 10))
    assert layout.fields(ours) == cdr.decode_odometry(ours) == tuple(map(float, range(1, 10)))


ROS_TEXT = st.text(st.characters(codec='utf-8', exclude_characters='\0'))  # C strings


@settings(max_examples=200, deadline=None)
@given(st.sampled_from([0, 1, 2, 3]), ROS_TEXT, ROS_TEXT, ROS_TEXT,
       st.dictionaries(ROS_TEXT, ROS_TEXT, max_size=8))
def test_a_serialized_diagnostic_status_is_the_message_rclpy_reads(
        level, name, message, hardware_id, values):
    data = cdr.encode_diagnostic_status(level, name, message, values, hardware_id)
    expected = DiagnosticStatus(level=bytes((level,)), name=name, message=message,
                                hardware_id=hardware_id,
                                values=[KeyValue(key=k, value=v) for k, v in values.items()])
    assert deserialize_message(data, DiagnosticStatus) == expected
    assert cdr.diagnostic_status(data) == (name, values)
