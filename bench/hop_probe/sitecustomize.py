"""
Timestamps of a node process's message callbacks and publishes, for ``bench/hop_times.py``.

Python imports this module at start-up when its directory is on ``PYTHONPATH``. With
``PULLTOY_HOP_LOG`` set to a directory, it wraps rclpy's subscription and service callbacks
and ``Publisher.publish``, and at exit writes ``<pid>.json`` there: the process's command
line and one ``[start, kind, name, end]`` (perf_counter seconds, the same clock in every
process) per callback (``in``: topic, ``serve``: service) and per publish (``pub``: topic).
About a microsecond an event, in the graph's processes and the skeleton's alike.
"""

import atexit
import json
import os
import signal
import sys
import time


def install(log_dir: str) -> None:
    """Wrap rclpy's callbacks and publish; write the events to ``log_dir`` at exit."""
    import rclpy.node
    import rclpy.publisher

    events = []
    clock = time.perf_counter
    record = events.append
    create_subscription = rclpy.node.Node.create_subscription
    create_service = rclpy.node.Node.create_service
    publish = rclpy.publisher.Publisher.publish

    def timed(callback, kind: str, name: str):
        def timed_callback(*args):
            start = clock()
            result = callback(*args)
            record((start, kind, name, clock()))
            return result
        return timed_callback

    def timed_subscription(node, msg_type, topic, callback, *args, **kwargs):
        return create_subscription(node, msg_type, topic,
                                   timed(callback, 'in', node.resolve_topic_name(topic)),
                                   *args, **kwargs)

    def timed_service(node, srv_type, name, callback, *args, **kwargs):
        return create_service(node, srv_type, name,
                              timed(callback, 'serve', node.resolve_service_name(name)),
                              *args, **kwargs)

    def timed_publish(publisher, msg) -> None:
        start = clock()
        publish(publisher, msg)
        record((start, 'pub', publisher.topic_name, clock()))

    def write() -> None:
        # The harness interrupts every process at the end, twice, perhaps while this runs:
        # once SIGINT is ignored, nothing cuts the file short.
        path = os.path.join(log_dir, f'{os.getpid()}.json')
        while True:
            try:
                signal.signal(signal.SIGINT, signal.SIG_IGN)
                with open(f'{path}.part', 'w') as file:
                    json.dump({'argv': sys.argv, 'events': events}, file)
                os.replace(f'{path}.part', path)
                return
            except KeyboardInterrupt:
                continue

    rclpy.node.Node.create_subscription = timed_subscription
    rclpy.node.Node.create_service = timed_service
    rclpy.publisher.Publisher.publish = timed_publish
    atexit.register(write)


if os.environ.get('PULLTOY_HOP_LOG'):
    install(os.environ['PULLTOY_HOP_LOG'])
