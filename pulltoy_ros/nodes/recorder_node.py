"""
recorder_node: record the graph's topics, as they arrive, to one rosbag2 ``.mcap`` per run.

Raw subscriptions (the CDR bytes are written untouched, no deserialize/serialize),
stamped with the receive time (this rclpy build's EventsExecutor fails on callbacks that
take the message info, so the send time is the receive time too), each topic's QoS adapted to
its publishers (as ``ros2 bag record`` does) and stored as ``offered_qos_profiles``.
Topics are discovered on a steady timer, so publishers that start later are recorded
too. SIGINT/SIGTERM (and any other exit through ``main``) finish the file; chunks are
flushed at least every ``flush_period`` s so a hard kill loses about that much
(``pulltoy recover`` rebuilds the rest).

Parameters: ``topics`` (names, relative ones resolved in the node's namespace; the
default ``['graph']`` means every topic of the pulltoy graph that has a publisher,
``['all']`` every topic but ROS's own), ``output`` (a file; empty: a new
``run_<time>.mcap`` in ``directory``), ``directory`` (``bags``), ``metadata``
(``key=value;key=value`` for the bag's ``pulltoy`` record, see docs/bags.md),
``flush_period`` (s) and ``discovery_period`` (s).
"""

from __future__ import annotations

import importlib
from pathlib import Path
import sys
import time
from typing import Any

from pulltoy_ros.bag import qos as bag_qos
from pulltoy_ros.bag import topics as graph
from pulltoy_ros.bag.errors import BagError
from pulltoy_ros.bag.writer import BagWriter, new_bag_path
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.nodes import rclpy_workarounds as workarounds
from pulltoy_ros.nodes.base import (Param, ParameterNode, positive_finite,
                                    report_stacks_on_sigusr1, steady_clock)
from pulltoy_ros.nodes.params_files import params_files, warn_unapplied_files
import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

ROS_OWN_TOPICS = frozenset({'/rosout', '/parameter_events'})
GRAPH_SELECTION = 'graph'
DRAIN_QUIET = 0.3   # s without a message that ends the drain after a stop signal
DRAIN_LIMIT = 5.0   # s the drain may take at most
ALL_SELECTION = 'all'


def message_class(type_name: str) -> Any:
    """Return the Python class of ``pkg/msg/Type``."""
    package, namespace, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.{namespace}'), name)


def parse_metadata(text: str) -> dict[str, str]:
    """``'a=1;b=x'`` -> ``{'a': '1', 'b': 'x'}``; raises ConfigError on an item without '='."""
    values = {}
    for item in filter(None, (part.strip() for part in text.split(';'))):
        key, sep, value = item.partition('=')
        if not sep or not key.strip():
            raise ConfigError(f'metadata item {item!r} is not key=value')
        values[key.strip()] = value.strip()
    return values


def _metadata_reason(name: str, value: str) -> str | None:
    try:
        parse_metadata(value)
    except ConfigError as error:
        return f'{name}: {error}'
    return None


class RecorderNode(ParameterNode):
    """Subscribe to the selected topics and write every message to one bag."""

    PARAMETERS = {
        'topics': Param([GRAPH_SELECTION], 'topics to record; [graph] or [all] to discover'),
        'output': Param('', 'bag file to create (empty: a new file in directory)'),
        'directory': Param('bags', 'folder of new bags when output is empty'),
        'metadata': Param('', "key=value;... for the bag's pulltoy metadata record",
                          _metadata_reason),
        'flush_period': Param(1.0, 'seconds of data per chunk at most', positive_finite),
        'discovery_period': Param(0.25, 'seconds between topic discoveries', positive_finite),
    }

    def __init__(self, **kwargs):
        super().__init__('recorder_node', **kwargs)
        output = self.values['output']
        path = Path(output) if output else new_bag_path(self.values['directory'])
        if path.suffix != '.mcap':
            path = path.with_name(path.name + '.mcap')
        self.writer = BagWriter(path, flush_period_ns=round(self.values['flush_period'] * 1e9),
                                metadata=parse_metadata(self.values['metadata'])).open()
        self.counts: dict[str, int] = {}
        self.subscriptions_by_topic: dict[str, Any] = {}
        # The graph's own topics are subscribed at once, with the graph's QoS, so that a
        # recorder started first misses nothing; others wait for discovery.
        for name, type_name in graph.GRAPH_TOPICS.items():
            topic = self.resolve_topic_name(name)
            if self.wanted(topic):
                latched = name in graph.LATCHED_TOPICS
                profile = bag_qos.default_profile('transient_local' if latched else 'volatile')
                self.subscribe(topic, type_name, [profile])
        self.discover()
        self.discovery_timer = self.create_timer(self.values['discovery_period'], self.on_tick,
                                                 clock=steady_clock())
        self.get_logger().info(f'recording to {path}')

    # -- discovery ----------------------------------------------------------------------

    def wanted(self, topic: str) -> bool:
        selection = self.values['topics']
        if selection == [ALL_SELECTION]:
            return topic not in ROS_OWN_TOPICS
        if selection == [GRAPH_SELECTION]:
            names = [self.resolve_topic_name(name) for name in graph.GRAPH_TOPICS]
        else:
            names = [self.resolve_topic_name(name) for name in selection]
        return topic in names

    def discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or not types or not self.wanted(topic):
                continue
            profiles = self.offered_profiles(topic)
            if profiles:
                self.subscribe(topic, types[0], profiles)

    def offered_profiles(self, topic: str) -> list[dict[str, Any]]:
        """Return the QoS of the topic's publishers, from their endpoint info."""
        return [bag_qos.profile_from_qos(p.qos_profile)
                for p in self.get_publishers_info_by_topic(topic)]

    def subscribe(self, topic: str, type_name: str, profiles: list[dict[str, Any]]) -> None:
        try:
            msg_type = message_class(type_name)
        except (ImportError, AttributeError, ValueError):
            self.get_logger().warning(f'cannot record {topic}: type {type_name} not installed')
            self.subscriptions_by_topic[topic] = None
            return
        self.counts[topic] = 0
        write = self.writer.write
        counts = self.counts
        channel: int | None = None

        def on_message(data: bytes) -> None:
            nonlocal channel
            received = time.time_ns()
            if channel is None:
                # Registered at the first message, when the publishers' QoS is known.
                channel = self.writer.add_topic(topic, type_name,
                                                self.offered_profiles(topic) or profiles)
            write(channel, data, received, received)
            counts[topic] += 1

        self.subscriptions_by_topic[topic] = self.create_subscription(
            msg_type, topic, on_message, bag_qos.subscription_qos(profiles), raw=True)
        self.get_logger().info(f'recording {topic} ({type_name})')

    def drain(self, executor: Any) -> None:
        """
        Take what is still queued: spin until no message came for DRAIN_QUIET s.

        Then take from every subscription directly until its queue is empty: the
        EventsExecutor of this rclpy build can leave a few delivered messages in a reader
        queue under load (seen as the last 3-4 messages of each topic missing from a bag).
        """
        deadline = time.monotonic() + DRAIN_LIMIT
        seen = -1
        quiet_since = time.monotonic()
        while time.monotonic() < deadline and rclpy.ok():
            total = sum(self.counts.values())
            if total != seen:
                seen, quiet_since = total, time.monotonic()
            elif time.monotonic() - quiet_since >= DRAIN_QUIET:
                break
            executor.spin_once(timeout_sec=0.02)
        for subscription in self.subscriptions_by_topic.values():
            with subscription.handle:
                while (taken := subscription.handle.take_message(
                        subscription.msg_type, subscription.raw)) is not None:
                    subscription.callback(taken[0])

    def on_tick(self) -> None:
        self.discover()
        self.writer.flush_if_due()

    def destroy_node(self) -> None:
        """Finish the bag on every way out (SIGINT, SIGTERM, errors) before the node goes."""
        self.writer.close()
        total = sum(self.counts.values())
        # stderr, not the ROS logger: after a signal the context (and /rosout) is gone.
        print(f'recorder_node: {self.writer.path}: {total} messages '
              f'({", ".join(f"{t} {n}" for t, n in self.counts.items())})', file=sys.stderr)
        super().destroy_node()


def run_recorder(args: list[str] | None = None) -> int:
    """
    Run the recorder: the Jazzy ``main()`` shape, stopped as every node is.

    A signal ends the spin loop (rclpy's handlers would shut the context down at once and
    drop what is still queued: :func:`~pulltoy_ros.nodes.rclpy_workarounds.stop_on_signals`),
    the node drains its subscriptions until they are quiet for ``DRAIN_QUIET`` s (at most
    ``DRAIN_LIMIT`` s), and the bag is finished.
    """
    report_stacks_on_sigusr1()
    command_line = sys.argv if args is None else args
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = workarounds.stop_on_signals()
    executor = EventsExecutor()
    node = None
    code = 0
    try:
        node = RecorderNode()
        warn_unapplied_files(node, params_files(command_line))
        executor.add_node(node)
        workarounds.spin(executor, stop)
        node.drain(executor)
    except (InvalidParameterValueException, ConfigError, BagError) as error:
        print(f'recorder_node: refused to start: {error}', file=sys.stderr)
        code = 2
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def main(args: list[str] | None = None) -> None:
    """Record until Ctrl-C or SIGTERM, then finish the bag."""
    code = run_recorder(args)
    if code:
        sys.exit(code)


if __name__ == '__main__':
    main()
