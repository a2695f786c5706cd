"""
player_node: republish a bag's topics with their recorded timing.

Each recorded topic gets a publisher of its type with the QoS it was recorded with
(transient local stays latched); messages go out as the recorded CDR bytes, in log-time
order, spaced by their log times divided by ``rate``. ``/clock`` (or a namespaced
``<ns>/clock``: any rosgraph_msgs/Clock topic) is republished only with ``clock:=true``;
if the bag has none, the player then publishes ``/clock`` at each message's log time.
``wait_subscribers`` (default 0) waits, up to ``wait_timeout`` s, until every topic has
that many subscribing nodes that will get its first message (see
:meth:`PlayerNode.wait_for_subscribers`). The node exits when the bag has been played
and every reliable message is acknowledged, or after ``ACK_TIMEOUT`` with a warning that
names the topics whose subscribers did not acknowledge theirs; Ctrl-C or SIGTERM stops the
play within ``STOP_LATENCY`` s (exit 0).

Parameters: ``bag`` (path), ``rate`` (> 0), ``clock``, ``topics`` (``['all']`` or names),
``wait_subscribers``, ``wait_timeout``.
"""

from __future__ import annotations

import sys
import time
from typing import Any, Sequence

from pulltoy_ros.bag import qos as bag_qos
from pulltoy_ros.bag import topics as graph
from pulltoy_ros.bag.errors import BagError
from pulltoy_ros.bag.reader import BagReader
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.nodes import rclpy_workarounds as workarounds
from pulltoy_ros.nodes.base import (non_negative, Param, ParameterNode, positive_finite,
                                    report_stacks_on_sigusr1)
from pulltoy_ros.nodes.recorder_node import ALL_SELECTION, message_class
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.duration import Duration
from rclpy.signals import SignalHandlerOptions

CLOCK_TYPE = 'rosgraph_msgs/msg/Clock'
ACK_TIMEOUT = Duration(seconds=5)
ASK_AGAIN = 1.0  # s without an answer before a subscribing node is asked again
STOP_LATENCY = 0.1  # s: the longest sleep between two looks at the stop signals


class PlayerNode(ParameterNode):
    """Publishers for a bag's topics and :meth:`play` to send its messages in time."""

    PARAMETERS = {
        'bag': Param('', 'the .mcap bag to play'),
        'rate': Param(1.0, 'playback speed factor', positive_finite),
        'clock': Param(False, 'publish /clock from the bag'),
        'topics': Param([ALL_SELECTION], 'topics to play; [all] for every one'),
        'wait_subscribers': Param(0, 'subscribers per topic to wait for before playing',
                                  non_negative),
        'wait_timeout': Param(10.0, 's to wait for those subscribers', positive_finite),
    }

    def __init__(self, **kwargs):
        super().__init__('player_node', **kwargs)
        if not self.values['bag']:
            raise ConfigError('player_node needs the bag parameter (a .mcap file)')
        self.reader = BagReader(self.values['bag']).open()
        self.publishers_by_topic: dict[str, Any] = {}
        self.played: dict[str, int] = {}
        selection = self.values['topics']
        clocks = [name for name, info in self.reader.topics.items()
                  if info.type_name == CLOCK_TYPE]
        for name, info in self.reader.topics.items():
            if name in clocks and not self.values['clock']:
                continue
            if selection != [ALL_SELECTION] and not any(graph.matches(name, t) for t in selection):
                continue
            self.publishers_by_topic[name] = self.create_publisher(
                message_class(info.type_name), name, bag_qos.publisher_qos(info.profiles))
            self.played[name] = 0
        self.clock_publisher = None
        if self.values['clock'] and not clocks:
            self.clock_publisher = self.create_publisher(message_class(CLOCK_TYPE), graph.CLOCK,
                                                         10)

    def wait_for_subscribers(self, stop: Sequence[int]) -> bool:
        """
        Wait until every topic has ``wait_subscribers`` nodes that have matched its writer.

        Both halves of each match count. A publisher's subscription count is the writer's
        half, and it still holds a killed node until its DDS lease runs out: a reader that
        matches the writer later loses what was sent before (volatile QoS). So each
        subscribing node is also asked for a parameter. Its answer means it has matched this
        node's request writer, which was announced after every topic writer, so it has
        matched those too.
        """
        wanted = self.values['wait_subscribers']
        deadline = time.monotonic() + self.values['wait_timeout']
        clients: dict[str, Any] = {}
        asked: dict[str, tuple[float, Any]] = {}
        ready: set[str] = set()
        while not stop and time.monotonic() < deadline:
            subscribers = {topic: subscribing_nodes(self, publisher.topic_name)
                           for topic, publisher in self.publishers_by_topic.items()}
            if all(len(subscribers[topic] & ready) >= wanted
                   and publisher.get_subscription_count() >= wanted
                   for topic, publisher in self.publishers_by_topic.items()):
                return True
            for node in set().union(*subscribers.values()) - ready:
                if node not in clients:
                    clients[node] = self.create_client(GetParameters, f'{node}/get_parameters')
                client = clients[node]
                sent, future = asked.get(node, (0.0, None))
                if future is not None and future.done():
                    ready.add(node)
                elif client.service_is_ready() and time.monotonic() - sent >= ASK_AGAIN:
                    asked[node] = (time.monotonic(),
                                   client.call_async(GetParameters.Request(names=[])))
            rclpy.spin_once(self, timeout_sec=0.01)
        return False

    def play(self, stop: Sequence[int]) -> dict[str, int]:
        """
        Send every message at its time; return the count per topic; warn if not acked.

        A signal in ``stop`` (:func:`~pulltoy_ros.nodes.rclpy_workarounds.stop_on_signals`)
        ends the play within ``STOP_LATENCY`` s, without waiting for acknowledgements.
        """
        rate = self.values['rate']
        start_wall = time.monotonic_ns()
        first: int | None = None
        for topic, log_time, _, data in self.reader.messages(list(self.publishers_by_topic)):
            first = log_time if first is None else first
            due = start_wall + (log_time - first) / rate
            while not stop and (delay := (due - time.monotonic_ns()) / 1e9) > 0:
                time.sleep(min(delay, STOP_LATENCY))
            if stop:
                return dict(self.played)
            if self.clock_publisher is not None:
                clock = message_class(CLOCK_TYPE)()
                clock.clock.sec, clock.clock.nanosec = divmod(log_time, 1_000_000_000)
                self.clock_publisher.publish(clock)
            self.publishers_by_topic[topic].publish(data)
            self.played[topic] += 1
        unacked = {topic: publisher.get_subscription_count()
                   for topic, publisher in self.publishers_by_topic.items()
                   if not publisher.wait_for_all_acked(ACK_TIMEOUT)}
        if unacked:  # a reliable reader that is gone or stalled: it may have missed some
            self.get_logger().warning(
                f'not acknowledged within {ACK_TIMEOUT.nanoseconds / 1e9:g} s: '
                + ', '.join(f'{topic} ({count} matched subscription(s))'
                            for topic, count in unacked.items()))
        return dict(self.played)

    def destroy_node(self) -> None:
        self.reader.close()
        super().destroy_node()


def subscribing_nodes(node, topic: str) -> set[str]:
    """Fully qualified names of the nodes that subscribe to ``topic``."""
    return {f"{info.node_namespace.rstrip('/')}/{info.node_name}"
            for info in node.get_subscriptions_info_by_topic(topic)}


def run_player(args: list[str] | None = None) -> int:
    """Play once, the Jazzy ``main()`` shape; exit code 2 on a refused bag or parameter."""
    report_stacks_on_sigusr1()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = workarounds.stop_on_signals()  # rclpy's handler broke the publish in flight
    node = None
    code = 0
    try:
        node = PlayerNode()
        if node.values['wait_subscribers'] and not node.wait_for_subscribers(stop) and not stop:
            node.get_logger().warning('not every topic got its subscribers; playing anyway')
        matched = {topic: publisher.get_subscription_count()
                   for topic, publisher in node.publishers_by_topic.items()}
        print(f'player_node: playing to {", ".join(f"{t} {n}" for t, n in matched.items())} '
              'matched subscription(s)', file=sys.stderr, flush=True)
        played = node.play(stop)
        print(f'player_node: {"stopped after" if stop else "played"} {sum(played.values())} '
              f'messages ({", ".join(f"{t} {n}" for t, n in played.items())})', file=sys.stderr)
    except (BagError, ConfigError) as error:
        print(f'player_node: {error}', file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def main(args: list[str] | None = None) -> None:
    code = run_player(args)
    if code:
        sys.exit(code)


if __name__ == '__main__':
    main()
