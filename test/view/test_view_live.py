"""The live view with real Foxglove WebSocket clients against a running lockstep graph."""

from __future__ import annotations

import json
from pathlib import Path
import socket
import subprocess
import sys
import threading

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.geometry import quaternion_to_yaw
from pulltoy_ros.msgs.convert import time_ns
from pulltoy_ros.testing.reference import lockstep_reference
from pulltoy_ros.testing.view_client import protobuf_class, ViewClient
from pulltoy_ros.tools.bringup import (
    episode_record, GraphOptions, NODES, run_graph, subscriber_names, write_params_file)
import pytest
from rclpy.serialization import deserialize_message
from std_srvs.srv import SetBool

pytestmark = pytest.mark.ros

DEEP = 100_000


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def start_viewed_graph(graph, tmp_path, port: int, task: str = 'ball', **view_params):
    """Start the lockstep graph paused, view_node on ``port``; (episodes, robot/odom)."""
    # No episode limit: clients come and go while the graph runs on.
    options = GraphOptions(task=task, episodes=10**9,
                           overrides={'sim_node': {'start_paused': True}})
    params = write_params_file(options, tmp_path / 'params.yaml')
    graph.start('view_node', params={'port': port, **view_params}, params_file=params,
                timeout=30.0)
    episodes = graph.collect('learner/episode', DiagnosticStatus, qos=DEEP, publishers=0)
    odometry = graph.collect('robot/odom', Odometry, qos=DEEP, publishers=0)
    for name in NODES:
        graph.start(name, params_file=params, wait=False)
    graph.spin_until(lambda: episodes.subscription.get_publisher_count() > 0, 30.0,
                     'the learner')
    graph.spin_until(lambda: odometry.subscription.get_publisher_count() > 0, 30.0, 'the sim')
    for name in NODES:
        graph.sync_with(name)
    return episodes, odometry


def view_listens(graph) -> bool:
    return 'view_node' in subscriber_names(graph.node, 'robot/odom')


def resume(graph) -> None:
    assert graph.call(SetBool, 'pause', SetBool.Request(data=False)).success


def test_client_reads_channels_and_the_pose_equals_robot_odom_at_its_stamp(ros_graph,
                                                                           tmp_path):
    port = free_port()
    episodes, odometry = start_viewed_graph(ros_graph, tmp_path, port)
    topics = ('/robot/odom', '/view/tf', '/view/scene', '/view/episodes', '/view/diagnostics')
    with ViewClient(f'ws://127.0.0.1:{port}', topics) as client:
        assert client.subprotocol in ('foxglove.sdk.v1', 'foxglove.websocket.v1')
        assert 'time' in client.server_info['capabilities']
        advertised = client.channels
        for topic in ('/robot/odom', '/ball/odom', '/cmd_vel', '/pulltoy/angle',
                      '/learner/episode', '/learner/reward', '/goal/pose', '/own_goal/pose',
                      '/clock', '/field/markers'):
            assert advertised[topic]['encoding'] == 'cdr', topic
            assert advertised[topic]['schemaEncoding'] == 'ros2msg', topic
        assert advertised['/robot/odom']['schemaName'] == 'nav_msgs/msg/Odometry'
        assert advertised['/view/scene']['schemaName'] == 'foxglove.SceneUpdate'
        ros_graph.spin_until(lambda: view_listens(ros_graph), 15.0, 'the view subscribing')
        resume(ros_graph)
        episodes.wait_for(5, timeout=60.0)
        client.wait_until(lambda: len(client.received('/view/episodes')) >= 3, 20.0,
                          'three episodes on view/episodes')
        # Transforms go out at most 20 times a second of wall time, however fast the graph.
        client.wait_until(lambda: len(client.received('/view/tf')) >= 3, 20.0,
                          'three transforms on view/tf')
    forwarded = client.received('/robot/odom')
    # The graph ran on while only the client was read: let the probe catch up.
    wanted = {log_time for log_time, _ in forwarded + client.received('/view/tf')}
    ros_graph.spin_until(lambda: wanted <= {time_ns(m.header.stamp) for m in odometry.messages},
                         15.0, 'every forwarded stamp in the probe')
    by_stamp = {time_ns(m.header.stamp): m for m in odometry.messages}

    assert len(forwarded) > 50
    for log_time, payload in forwarded:
        message = deserialize_message(payload, Odometry)
        assert log_time == time_ns(message.header.stamp)  # the view's clock is sim time
        assert message == by_stamp[log_time], f'robot/odom at {log_time} changed on the way'

    transforms_class = protobuf_class(advertised['/view/tf'])
    checked = 0
    for log_time, payload in client.received('/view/tf'):
        robot = next(t for t in transforms_class.FromString(payload).transforms
                     if t.child_frame_id == 'robot')
        stamp = robot.timestamp.seconds * 1_000_000_000 + robot.timestamp.nanos
        assert stamp == log_time
        pose = by_stamp[stamp].pose.pose
        assert (robot.translation.x, robot.translation.y) == (pose.position.x, pose.position.y)
        q, r = pose.orientation, robot.rotation
        assert quaternion_to_yaw(r.x, r.y, r.z, r.w) == pytest.approx(
            quaternion_to_yaw(q.x, q.y, q.z, q.w), abs=1e-12)
        checked += 1
    assert checked >= 3, 'the view sent too few transforms to check'

    scene_class = protobuf_class(advertised['/view/scene'])
    ids = {e.id for _, payload in client.received('/view/scene')
           for e in scene_class.FromString(payload).entities}
    assert {'field', 'goals', 'robot', 'ball', 'command', 'paths'} <= ids
    assert client.times and max(client.times) <= max(by_stamp)

    curve = [json.loads(payload) for _, payload in client.received('/view/episodes')]
    # The summaries too: one goes out after its episode's reset request, so the probe may
    # hold the next episode's states and not yet the summary the view forwarded.
    episodes.wait_for(max(point['episode'] for point in curve) + 1, timeout=15.0)
    records = [episode_record(m) for m in episodes.messages]
    for point in curve:
        assert point['steps'] == records[point['episode']]['steps']
    assert len(client.received('/view/diagnostics')) == len(curve)


def test_clients_that_never_read_or_keep_reconnecting_neither_stall_nor_change_the_graph(
        ros_graph, tmp_path):
    # The rate with a client connected is bench/bench_view.py's figure (a timed check here
    # would measure this shared machine); a view that waits for a client stalls the graph,
    # which the bounded waits below catch.
    port = free_port()
    url = f'ws://127.0.0.1:{port}'
    episodes, _ = start_viewed_graph(ros_graph, tmp_path, port)
    every = ['/robot/odom', '/ball/odom', '/cmd_vel', '/pulltoy/angle', '/learner/episode',
             '/view/scene', '/view/tf', '/view/wheels', '/view/episodes']
    resume(ros_graph)
    reconnects = 0
    for _ in range(3):
        stuck = ViewClient(url, every, read=False).start()
        watcher = ViewClient(url, ['/robot/odom']).start()
        try:
            for _ in range(3):
                flaky = ViewClient(url, every).start()
                flaky.close()
                reconnects += 1
                episodes.wait_for(len(episodes) + 5, timeout=60.0)
            last_state = ros_graph.collect('robot/odom', Odometry, qos=10, publishers=1)
            last_state.wait_for(1, timeout=10.0)
            # The reading client still gets fresh states while the stuck one holds nothing up.
            watcher.wait_until(lambda: watcher.received('/robot/odom') and watcher.received(
                '/robot/odom')[-1][0] >= time_ns(last_state.last.header.stamp), 20.0,
                'the latest state at the reading client')
            ros_graph.node.destroy_subscription(last_state.subscription)
        finally:
            stuck.close()
            watcher.close()
    assert reconnects == 9
    # Viewers coming and going mid-run change nothing in it: the run equals the core's.
    records = [episode_record(m) for m in episodes.messages]
    reference = lockstep_reference(LearnerArgs(task='ball', seed=1), len(records), sim_seed=0)
    assert [(e['episode'], e['steps'], e['success']) for e in records] == [
        (e.episode, e.steps, e.success) for e in reference.episodes]


def pulltoy(*args: str, env=None) -> subprocess.CompletedProcess:
    command = [str(Path(sys.executable).parent / 'pulltoy'), *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=120, env=env)


def test_graph_view_on_a_port_in_use_exits_2_naming_it_before_any_node_starts(tmp_path):
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = pulltoy('graph', '--view', '--view-port', str(port), '--isolated',
                         '--episodes', '1', '--no-record', '--workdir', str(tmp_path))
    assert result.returncode == 2, result.stderr
    assert f'pulltoy graph: error: cannot serve the Foxglove view on 127.0.0.1:{port}: the port ' \
        'is in use' in result.stderr
    assert not list(tmp_path.glob('*.log')), 'a node was started'


def test_view_node_on_a_port_in_use_refuses_to_start_with_exit_2(ros_graph):
    with socket.socket() as taken:
        taken.bind(('127.0.0.1', 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = subprocess.run(
            [str(Path(sys.executable).parent / 'view_node'), '--ros-args', '-p',
             f'port:={port}'], capture_output=True, text=True, timeout=120, env=ros_graph.env)
    assert result.returncode == 2
    assert f'refused to start: cannot serve the Foxglove view on 127.0.0.1:{port}: the port ' \
        'is in use' in result.stderr


def test_graph_view_wait_starts_the_run_once_a_client_listens_and_serves_it(tmp_path):
    port = free_port()
    client = ViewClient(f'ws://127.0.0.1:{port}', ['/view/episodes', '/view/scene'],
                        connect_timeout=60.0)
    connector = threading.Thread(target=client.start, kwargs={'timeout': 60.0}, daemon=True)
    connector.start()
    try:
        result = run_graph(GraphOptions(task='ball', episodes=3, isolated=True, record=False,
                                        progress=False, workdir=str(tmp_path), view=True,
                                        view_wait=True, view_port=port))
        client.wait_until(lambda: client.received('/view/episodes'), 10.0, 'an episode')
    finally:
        client.close()
    assert len(result.episodes) == 3
    first = json.loads(client.received('/view/episodes')[0][1])
    assert first['episode'] == 0  # nothing ran before the client was there
    assert client.received('/view/scene')
