"""The view's pieces without ROS: scene, forwarding, bounded queue, address errors."""

from __future__ import annotations

import base64
import json
import math
import socket
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import foxglove
from pulltoy_ros.core.geometry import quaternion_to_yaw
from pulltoy_ros.core.world import WorldConfig
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.convert import state_to_cdr
from pulltoy_ros.testing.view_client import protobuf_class, ViewClient
from pulltoy_ros.view.scene import SceneBuilder
from pulltoy_ros.view.server import (
    check_address, graph_schemas, QueuedStream, start_server, url, ViewError, ViewStream)
import pytest
from rclpy.serialization import deserialize_message, serialize_message

CONFIG = WorldConfig()


def state(x: float, y: float, yaw: float, bx: float, by: float):
    return [x, y, yaw, 0.5, 0.3, bx, by, 0.0, 0.0]


def wait_until(predicate, what: str, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f'no {what} within {timeout} s'
        time.sleep(0.01)


def served_stream(**kwargs):
    context = foxglove.Context()
    stream = ViewStream(context, graph_schemas(), CONFIG, **kwargs)
    server = start_server('test', '127.0.0.1', 0, context, listener=stream)
    stream.server = server
    return stream, server


def test_scene_has_every_entity_at_the_latest_state_with_the_robot_heading():
    builder = SceneBuilder(CONFIG, path_length=1.0)
    for step in range(60):
        builder.robot(step, 0.01 * step, 0.0, 0.0, 0.0, math.sin(0.25), math.cos(0.25))
        builder.ball(step, 0.3, 0.1)
    builder.command(0.2)
    scene = protobuf_class({'schema': _schema(builder.scene()), 'schemaName':
                            'foxglove.SceneUpdate'}).FromString(builder.scene().encode())
    entities = {e.id: e for e in scene.entities}
    assert set(entities) == {'field', 'goals', 'robot', 'ball', 'command', 'paths'}
    robot = entities['robot'].cubes[0].pose
    assert robot.position.x == pytest.approx(0.59)
    assert quaternion_to_yaw(robot.orientation.x, robot.orientation.y, robot.orientation.z,
                             robot.orientation.w) == pytest.approx(0.5)
    arrow = entities['command'].arrows[0].pose.orientation
    assert quaternion_to_yaw(arrow.x, arrow.y, arrow.z, arrow.w) == pytest.approx(0.7)
    robot_path = entities['paths'].lines[0].points
    assert len(robot_path) == builder.path_states == 40  # 1 s of sim time at 40 Hz
    assert robot_path[-1].x == pytest.approx(0.59)
    assert entities['robot'].timestamp.nanos == 59


def _schema(message) -> str:
    return base64.b64encode(type(message).get_schema().data).decode()


def test_scene_paths_start_over_on_a_new_episode_or_a_jump_and_ignore_nan():
    builder = SceneBuilder(CONFIG)
    builder.robot(1, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    builder.robot(2, 0.01, 0.0, 0.0, 0.0, 0.0, 1.0)
    assert len(builder.robot_path) == 2
    assert not builder.robot(3, math.nan, 0.0, 0.0, 0.0, 0.0, 1.0)
    assert builder.robot_pose[0] == 0.01
    builder.robot(4, 0.5, 0.5, 0.0, 0.0, 0.0, 1.0)  # teleported: a reset
    assert list(builder.robot_path) == [(4, 0.5, 0.5)]
    builder.new_episode()
    assert not builder.robot_path


def test_an_episode_end_that_comes_after_the_next_start_keeps_the_next_episodes_path():
    # learner/episode names its last state's stamp; the sim's start state, another writer's,
    # may reach the view first.
    builder = SceneBuilder(CONFIG)
    for stamp in range(1, 6):  # the episode, its last state at 5, then the next from 6
        builder.robot(1000 + stamp, 0.01 * stamp, 0.0, 0.0, 0.0, 0.0, 1.0, state_ns=stamp)
        builder.ball(1000 + stamp, 0.3, 0.01 * stamp, state_ns=stamp)
    for stamp in (6, 7):  # a start close to the last position: no jump to tell it by
        builder.robot(1000 + stamp, 0.06, 0.01 * stamp, 0.0, 0.0, 0.0, 1.0, state_ns=stamp)
        builder.ball(1000 + stamp, 0.3, 0.5, state_ns=stamp)
    builder.new_episode(5)
    assert [point[0] for point in builder.robot_path] == [6, 7]
    assert [point[0] for point in builder.ball_path] == [6, 7]
    scene = protobuf_class({'schema': _schema(builder.scene()), 'schemaName':
                            'foxglove.SceneUpdate'}).FromString(builder.scene().encode())
    paths = next(entity for entity in scene.entities if entity.id == 'paths')
    assert [[(p.x, p.y) for p in line.points] for line in paths.lines] == [
        [(0.06, 0.06), (0.06, 0.07)], [(0.3, 0.5), (0.3, 0.5)]]


def test_diagnostic_array_wraps_the_status_bytes_so_rclpy_reads_them_back():
    status = DiagnosticStatus(name='learner_node/episode', message='done', hardware_id='x',
                              values=[KeyValue(key='episode', value='7')])
    array = deserialize_message(cdr.diagnostic_array(3_000_000_005, serialize_message(status)),
                                DiagnosticArray)
    assert (array.header.stamp.sec, array.header.stamp.nanosec) == (3, 5)
    assert list(array.status) == [status]


def test_stream_forwards_bytes_as_they_are_at_sim_time_and_counts_missed_states():
    stream, server = served_stream()
    period = round(CONFIG.control_period * 1e9)
    with ViewClient(url(server, '127.0.0.1'), ['/robot/odom', '/view/wheels']) as client:
        wait_until(lambda: len(stream._subscribers) == 2, 'the subscriptions at the server')
        sent = []
        for step in (1, 2, 5):  # states 3 and 4 never arrive
            robot, ball = state_to_cdr(state(0.1 * step, 0, 0, 0.2, 0), CONFIG, step * period)
            stream.handle('/robot/odom', robot)
            stream.handle('/ball/odom', ball)
            sent.append((step * period, robot))
        client.wait_until(lambda: len(client.received('/robot/odom')) == 3, 10.0, '3 states')
        client.wait_until(lambda: len(client.received('/view/wheels')) == 3, 10.0, 'wheels')
    assert client.received('/robot/odom') == sent
    wheels = json.loads(client.received('/view/wheels')[0][1])
    assert (wheels['right'], wheels['left']) == pytest.approx((0.5, 0.3))
    assert stream.states_missed == 2
    stream.handle('/robot/odom', b'\x00\x01\x00\x00garbage')
    assert stream.undecodable == 1
    server.stop()


def test_queued_stream_drops_the_oldest_when_full_and_counts_it():
    release = threading.Event()
    handled = []

    class SlowStream:
        dropped = 0
        scene_period = 0.01

        def handle(self, topic, data):
            release.wait(10.0)
            handled.append(data)

        def tick(self, force=False):
            pass

    queued = QueuedStream(SlowStream(), size=3)
    queued.push('/robot/odom', b'0')
    wait_until(lambda: not queued.queue, 'the thread to take the first message')
    for index in range(1, 11):
        queued.push('/robot/odom', str(index).encode())
    assert queued.stream.dropped == 7
    release.set()
    queued.close()
    assert handled == [b'0', b'8', b'9', b'10']


def test_an_address_in_use_is_refused_naming_it():
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(ViewError, match=f'127.0.0.1:{port}: the port is in use'):
            check_address('127.0.0.1', port)
        context = foxglove.Context()
        with pytest.raises(ViewError, match=f'127.0.0.1:{port}'):
            start_server('x', '127.0.0.1', port, context)
    with pytest.raises(ViewError, match='0..65535'):
        check_address('127.0.0.1', 70000)
    with pytest.raises(ViewError, match="'no.such.host.invalid' cannot be resolved"):
        check_address('no.such.host.invalid', 8765)
