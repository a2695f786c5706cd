"""The compiled encoding and decoding give the bytes and states of the general path."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
import numpy as np
from pulltoy_ros.core.agent import Agent, Mode
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.control import angle_to_twist, MAX_ANGLE, twist_to_wheels
from pulltoy_ros.core.world import STATE_SIZE, World, WorldConfig
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.cdr_kernels import (
    AngleTwister, MAX_STAMP_NS, OdometryPairDecoder, OdometryPairEncoder)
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


# -- the nodes' every-step calls: each is the general path's chain, bit for bit -----------

@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), stamps)
def test_the_sims_step_on_a_twist_is_world_step_and_state_to_cdr(seed, stamp):
    rng = np.random.default_rng(seed)
    compiled, general = World(CONFIG), World(CONFIG)
    compiled.reset(np.random.default_rng(seed))
    general.reset(np.random.default_rng(seed))
    encoder = OdometryPairEncoder()
    for linear, angular in zip(rng.uniform(-1.5, 1.5, 30), rng.uniform(-40.0, 40.0, 30)):
        data = cdr.encode_twist(linear, angular)  # up to twice max_wheel_speed
        stepped = encoder.step(data, compiled, stamp)
        wheels = twist_to_wheels(*cdr.decode_twist(data), CONFIG.wheel_separation)
        general.step(*wheels)
        assert stepped.wheels == wheels
        assert compiled.state.tobytes() == general.state.tobytes()
        assert (stepped.robot, stepped.ball) == state_to_cdr(general.state[:, 0], CONFIG, stamp)


def test_a_twist_the_sim_cannot_use_changes_nothing_and_is_left_to_the_general_path():
    world = World(CONFIG)
    world.reset(np.random.default_rng(4))
    before = world.state.copy()
    good = cdr.encode_twist(0.3, 1.0)
    for data in (b'', good[:-1], b'\0\0' + good[2:], cdr.encode_twist(math.nan, 0.0),
                 cdr.encode_twist(0.0, math.inf), cdr.encode_twist(math.inf, -math.inf)):
        assert OdometryPairEncoder().step(data, world, 7) is None, data
    assert world.state.tobytes() == before.tobytes()


@pytest.mark.parametrize('mode', list(Mode))
def test_the_learners_step_on_the_sims_pair_is_agent_step_of_cdr_to_state(mode):
    args = LearnerArgs(task='ball_to_goal', target='switch', init_episodes=64,
                       epsilon_decay_episodes=5)
    compiled, general = Agent(args, CONFIG, mode=mode), Agent(args, CONFIG, mode=mode)
    decoder = OdometryPairDecoder(CONFIG.wheel_separation, BOUNDS)
    world = World(CONFIG)
    rng = np.random.default_rng(5)
    world.reset(rng)
    nan_pair = state_to_cdr(np.full(STATE_SIZE, math.nan), CONFIG, 0)
    for step in range(1500):
        if step % 100 == 50:  # refused, and nothing changed: the next step is as if unseen
            assert decoder.step(*nan_pair, compiled) is None
        robot, ball = state_to_cdr(world.state[:, 0], CONFIG, step)
        result = decoder.step(robot, ball, compiled)
        assert result == general.step(cdr_to_state(robot, ball, CONFIG))
        if result.done:
            world.reset(rng)
            continue
        linear, angular = angle_to_twist(result.angle, 'pulltoy', 1.0, 1.0,
                                         CONFIG.wheel_separation, CONFIG.max_wheel_speed)
        world.step(*twist_to_wheels(linear, angular, CONFIG.wheel_separation))
    assert compiled.episodes == general.episodes >= 3
    assert compiled.table.tobytes() == general.table.tobytes()


@settings(max_examples=300, deadline=None)
@given(st.floats(-7.0, 7.0), st.sampled_from(['pulltoy', 'thruster']))
def test_the_pulltoy_nodes_step_gives_the_twist_of_angle_to_twist(angle, method):
    parameters = (1.0, 1.5, CONFIG.wheel_separation, CONFIG.max_wheel_speed)
    twist = AngleTwister().twist_of(cdr.encode_float64(angle), method == 'thruster',
                                    *parameters)
    if abs(angle) > MAX_ANGLE:
        assert twist is None
    else:
        assert twist == cdr.encode_twist(*angle_to_twist(angle, method, *parameters))


def test_an_angle_the_pulltoy_node_cannot_use_is_left_to_the_general_path():
    good = cdr.encode_float64(0.5)
    for data in (b'', good[:-1], b'\0\0' + good[2:], cdr.encode_float64(math.nan),
                 cdr.encode_float64(-math.inf)):
        assert AngleTwister().twist_of(data, False, 1.0, 1.0, 0.075, 1.2) is None, data
