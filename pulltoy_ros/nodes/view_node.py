"""
view_node: serve the running graph to Foxglove (desktop or web: "Open connection").

Every graph topic is advertised at once with its ``ros2msg`` schema (the definition the
bags carry) and forwarded as the CDR bytes that arrived (raw subscriptions), plus a 3D
scene on the Foxglove schemas (``view/scene``, ``view/tf``) and ``view/stats``; see
:mod:`pulltoy_ros.view`. The server's ``Time`` is the graph's sim time, read from the
``robot/odom`` stamps, so in lockstep the view follows sim time as fast as it runs.

The graph is never made to wait for the view (but by ``pulltoy graph --view-wait``, whose
sim sends its first state once the view's odometry readers are matched):

- a topic is subscribed only while a client listens to it (or to the scene, which needs
  the odometry, the angle and the episodes; the odometry while any client listens), so
  with no client connected the node takes nothing from the graph; the sim's ``/clock``
  and ``field/markers``, which it sends only while someone listens, stay off unless a
  client asks for them;
- the streams are subscribed best effort (a slow view is never a reliable reader the sim
  has to serve), latched goals and ``learner/episode`` reliably;
- the callbacks only append to a bounded queue (oldest dropped and counted); one thread
  forwards, and the SDK bounds each client's backlog the same way.

Parameters: ``host`` (default ``127.0.0.1``: this machine only; the protocol has no
authentication, so binding another address lets anyone who reaches it watch the graph),
``port`` (8765), ``scene_rate`` (scene updates per second of wall time), ``path_length``
(s of sim time of the drawn paths), ``queue_size``, and the world constants (``/**`` of
the params file) for the field's dimensions.
"""

from __future__ import annotations

import sys
from typing import Any

import foxglove
from pulltoy_ros.bag import topics as graph
from pulltoy_ros.nodes.base import (
    LATCHED_QOS, main_of, Param, ParameterNode, positive_finite, steady_clock, world_config,
    world_config_reason, world_parameters)
from pulltoy_ros.nodes.recorder_node import message_class
from pulltoy_ros.view import DEFAULT_HOST, DEFAULT_PORT
from pulltoy_ros.view.server import graph_schemas, QueuedStream, start_server, url, ViewStream
from rclpy.qos import QoSProfile, ReliabilityPolicy

SUBSCRIBE_POLL = 0.1  # s between checks of what the clients listen to
# Streams: best effort, so the sim never waits for or repeats a sample to the view.
# (Keep last, volatile: rclpy's defaults.)
VIEW_STREAM_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
# The learning curve should lose no episode: reliable, about 3 s of lockstep episodes.
EPISODE_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
FIXED_AT_START = ('host', 'port', 'queue_size')


def port_number(name: str, value) -> str | None:
    return None if 0 <= value <= 65535 else f'{name} must be in 0..65535, got {value!r}'


def topic_qos(topic: str) -> QoSProfile:
    if any(graph.matches(topic, name) for name in graph.LATCHED_TOPICS):
        return LATCHED_QOS
    return EPISODE_QOS if graph.matches(topic, graph.EPISODE) else VIEW_STREAM_QOS


class ViewNode(ParameterNode):
    """The Foxglove server of the graph; see the module docstring."""

    PARAMETERS = {
        **world_parameters(),
        'host': Param(DEFAULT_HOST, 'address to serve on (127.0.0.1: this machine only)'),
        'port': Param(DEFAULT_PORT, 'TCP port of the WebSocket server (0: any free one)',
                      port_number),
        'scene_rate': Param(20.0, 'scene updates per second of wall time', positive_finite),
        'path_length': Param(3.0, 's of sim time of the drawn robot and ball paths',
                             positive_finite),
        'queue_size': Param(1000, 'messages queued for forwarding before the oldest drops',
                            lambda name, value: None if value >= 1 else f'{name} must be >= 1'),
    }

    def __init__(self, **kwargs):
        super().__init__('view_node', **kwargs)
        namespace = self.get_namespace()
        self.types = {graph.absolute(name, namespace): type_name
                      for name, type_name in graph.GRAPH_TOPICS.items()}
        context = foxglove.Context()
        self.stream = ViewStream(context, graph_schemas(namespace), world_config(self.values),
                                 namespace=namespace, scene_rate=self.values['scene_rate'],
                                 path_length=self.values['path_length'])
        host = self.values['host']
        self.server = start_server('pulltoy_ros view_node', host, self.values['port'], context,
                                   listener=self.stream)
        self.stream.server = self.server
        self.queued = QueuedStream(self.stream, self.values['queue_size'])
        self.subscriptions_by_topic: dict[str, Any] = {}
        self.poll_timer = self.create_timer(SUBSCRIBE_POLL, self.update_subscriptions,
                                            clock=steady_clock())
        self.url = url(self.server, host)
        self.get_logger().info(f'serving the graph to Foxglove on {self.url} '
                               '(Foxglove: Open connection)')

    def update_subscriptions(self) -> None:
        """Subscribe to what the clients listen to now; drop the rest."""
        wanted = self.stream.wanted()
        for topic in set(self.subscriptions_by_topic) - wanted:
            self.destroy_subscription(self.subscriptions_by_topic.pop(topic))
            if topic == self.stream.roles.robot:
                self.stream.forget_gaps()
        for topic in wanted - set(self.subscriptions_by_topic):
            self.subscriptions_by_topic[topic] = self.create_subscription(
                message_class(self.types[topic]), topic, self.queued.pusher(topic),
                topic_qos(topic), raw=True)

    def check_values(self, values) -> str | None:
        if self._declared:
            changed = [name for name in FIXED_AT_START if values[name] != self.values[name]]
            if changed:
                return f'{", ".join(changed)} cannot change while serving; restart view_node'
        return world_config_reason(values)

    def apply(self, names: set[str]) -> None:
        self.stream.configure(world_config(self.values), self.values['scene_rate'],
                              self.values['path_length'])

    def destroy_node(self) -> None:
        self.queued.close()
        self.server.stop()
        # stderr, not the ROS logger: after a signal the context (and /rosout) is gone.
        print(f'view_node: {self.url}: {self.stream.summary()}', file=sys.stderr)
        super().destroy_node()


main = main_of(ViewNode)

if __name__ == '__main__':
    main()
