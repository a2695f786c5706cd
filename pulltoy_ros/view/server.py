"""
The Foxglove WebSocket server of the view, shared by the live graph and bag playback.

:func:`start_server` runs the SDK's server (the Foxglove WebSocket protocol, subprotocols
``foxglove.sdk.v1`` / ``foxglove.websocket.v1``) on ``host:port`` and turns a failed bind
into a :class:`ViewError` naming the address. :class:`ViewStream` owns the channels:

- one per graph topic, schema ``ros2msg`` (the message definition the bags carry) and
  encoding ``cdr``: the messages are forwarded as the bytes that arrived;
- ``view/scene`` (``foxglove.SceneUpdate``) and ``view/tf`` (``foxglove.FrameTransforms``),
  built by :class:`~pulltoy_ros.view.scene.SceneBuilder` from ``robot/odom``,
  ``ball/odom``, ``pulltoy/angle`` and ``learner/episode``, at most ``scene_rate`` times a
  second of wall time (the server's ``Time`` follows with them);
- for the panels that cannot plot the graph's own messages: ``view/wheels`` (JSON, the
  wheel speeds ``V_r``, ``V_l`` of each ``robot/odom``), ``view/episodes`` (JSON, one per
  ``learner/episode``: episode, return, steps, success and the success rate of the last
  100: the learning curve) and ``view/diagnostics`` (``diagnostic_msgs/DiagnosticArray``
  holding each episode's status as it came, for the Diagnostics panels);
- ``view/stats`` (JSON, once a second): messages received per topic, forwarded, dropped
  by the bounded queue, states missed (gaps in the odometry stamps) and undecodable ones.

:class:`QueuedStream` puts a bounded queue and one thread in front of a stream, so that
whoever receives the messages (a ROS callback) only appends: when the thread falls
behind, the oldest message is dropped and counted. The SDK bounds what it holds for each
client in the same way (``message_backlog_size``, oldest dropped), so a client that reads
slowly or never never holds anything up.
"""

from __future__ import annotations

from collections import deque
import socket
import threading
import time
from typing import Any, Callable, NamedTuple

import foxglove
from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel
from foxglove.websocket import Capability, ChannelView, Client, WebSocketServer

from pulltoy_ros.bag import schema
from pulltoy_ros.bag import topics as graph
from pulltoy_ros.bag.analysis import episode_stamp, is_true
from pulltoy_ros.core.control import twist_to_wheels
from pulltoy_ros.core.errors import ConfigError, PulltoyError
from pulltoy_ros.core.world import WorldConfig
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.errors import MessageError
from pulltoy_ros.view import ws_url
from pulltoy_ros.view.scene import SceneBuilder

SCENE_TOPIC = 'view/scene'
TF_TOPIC = 'view/tf'
WHEELS_TOPIC = 'view/wheels'
EPISODES_TOPIC = 'view/episodes'
DIAGNOSTICS_TOPIC = 'view/diagnostics'
STATS_TOPIC = 'view/stats'
DIAGNOSTIC_ARRAY = 'diagnostic_msgs/msg/DiagnosticArray'
SUCCESS_WINDOW = 100     # episodes of the running success rate in view/episodes
STATS_PERIOD = 1.0       # s of wall time between view/stats messages
CLIENT_BACKLOG = 1024    # messages the SDK holds per client before it drops the oldest
FORWARD_POLL = 0.02      # s between the forwarder's looks at its queue (50 wake-ups a second)
RAW_ENCODING = 'cdr'


class ViewError(PulltoyError):
    """The view cannot be served (address in use, bad host or port)."""


class TopicSchema(NamedTuple):
    """What a forwarded topic is advertised with."""

    name: str          # pkg/msg/Type
    encoding: str      # ros2msg
    data: bytes        # the message definition


def graph_schemas(namespace: str = '/') -> dict[str, TopicSchema]:
    """Return the graph's topics (absolute, in ``namespace``) with the schemas bags carry."""
    return {graph.absolute(name, namespace): TopicSchema(
        type_name, schema.SCHEMA_ENCODING, schema.message_definition(type_name).encode())
        for name, type_name in graph.GRAPH_TOPICS.items()}


def check_address(host: str, port: int) -> None:
    """Raise :class:`ViewError` unless ``host:port`` can be bound now (checked early, by CLIs)."""
    if not isinstance(port, int) or not 0 <= port <= 65535:
        raise ViewError(f'view port must be an integer in 0..65535, got {port!r}')
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as error:
        raise ViewError(f'view host {host!r} cannot be resolved ({error.strerror})') from None
    family, kind, proto, _, address = infos[0]
    with socket.socket(family, kind, proto) as probe:
        # As the server binds (SO_REUSEADDR): a socket in TIME_WAIT is no conflict.
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind(address)
        except OSError as error:
            raise ViewError(_bind_message(host, port, error.strerror or str(error))) from None


def _bind_message(host: str, port: int, reason: str) -> str:
    if 'in use' in reason.lower():
        return (f'cannot serve the Foxglove view on {host}:{port}: the port is in use '
                '(another view, foxglove_bridge or server?); choose another port '
                '(--view-port, or -p port:=N)')
    return f'cannot serve the Foxglove view on {host}:{port}: {reason}'


def start_server(name: str, host: str, port: int, context: foxglove.Context,
                 listener: Any = None, playback_range: tuple[int, int] | None = None,
                 backlog: int = CLIENT_BACKLOG) -> WebSocketServer:
    """Start the WebSocket server; :class:`ViewError` names the address if it cannot bind."""
    check_address(host, port)
    try:
        return foxglove.start_server(
            name=name, host=host, port=port, context=context, server_listener=listener,
            capabilities=[Capability.Time], playback_time_range=playback_range,
            message_backlog_size=backlog)
    except RuntimeError as error:  # the SDK's FoxgloveError
        raise ViewError(_bind_message(host, port, str(error))) from None


def url(server: WebSocketServer, host: str) -> str:
    """``ws://host:port`` of a running server (its real port when asked for port 0)."""
    return ws_url(host, server.port)


class Roles(NamedTuple):
    """The forwarded topic names the scene is built from (absolute)."""

    robot: str
    ball: str
    angle: str
    episode: str

    @classmethod
    def find(cls, names: list[str]) -> Roles:
        """Pick the graph's topics among ``names`` (any namespace; '' where missing)."""
        def pick(wanted: str) -> str:
            return next((name for name in names if graph.matches(name, wanted)), '')
        return cls(pick(graph.ROBOT_ODOM), pick(graph.BALL_ODOM), pick(graph.ANGLE),
                   pick(graph.EPISODE))


class ViewStream:
    """
    Forward graph messages to Foxglove and build the scene from them; see the module doc.

    ``handle`` must be called from one thread at a time. Log times: a bag's own, or, live
    (``log_time`` None), the odometry's stamp, which is sim time, and for every other
    message the latest such stamp, so the view follows sim time in both modes.
    """

    def __init__(self, context: foxglove.Context, schemas: dict[str, TopicSchema],
                 config: WorldConfig, *, namespace: str = '/', scene_rate: float = 20.0,
                 path_length: float = 3.0):
        self.context = context  # channels close when their context is collected
        self.channels = {topic: foxglove.Channel(
            topic, schema=foxglove.Schema(name=s.name, encoding=s.encoding, data=s.data),
            message_encoding=RAW_ENCODING, context=context) for topic, s in schemas.items()}
        self.scene_channel = SceneUpdateChannel(graph.absolute(SCENE_TOPIC, namespace),
                                                context=context)
        self.tf_channel = FrameTransformsChannel(graph.absolute(TF_TOPIC, namespace),
                                                 context=context)

        def json_channel(name: str, properties: dict[str, str]) -> foxglove.Channel:
            return foxglove.Channel(graph.absolute(name, namespace), context=context, schema={
                'type': 'object', 'properties': {k: {'type': v} for k, v in properties.items()}})

        self.wheels_channel = json_channel(WHEELS_TOPIC, {'right': 'number', 'left': 'number'})
        self.episodes_channel = json_channel(EPISODES_TOPIC, {
            'episode': 'integer', 'return': 'number', 'steps': 'integer', 'success': 'integer',
            'success_rate': 'number'})
        self.stats_channel = json_channel(STATS_TOPIC, {
            'received': 'object', 'forwarded': 'integer', 'dropped': 'integer',
            'states_missed': 'integer', 'undecodable': 'integer', 'sim_time_ns': 'integer'})
        self.diagnostics_channel = foxglove.Channel(
            graph.absolute(DIAGNOSTICS_TOPIC, namespace), message_encoding=RAW_ENCODING,
            context=context, schema=foxglove.Schema(
                name=DIAGNOSTIC_ARRAY, encoding=schema.SCHEMA_ENCODING,
                data=schema.message_definition(DIAGNOSTIC_ARRAY).encode()))
        self.successes: deque[int] = deque(maxlen=SUCCESS_WINDOW)
        self.roles = Roles.find(list(schemas))
        self.configure(config, scene_rate, path_length)
        self.server: WebSocketServer | None = None
        self.clock_ns = 0                 # latest sim time (live) or log time (bags)
        self.received = dict.fromkeys(schemas, 0)
        self.forwarded = 0
        self.undecodable = 0
        self.states_missed = 0
        self.dropped = 0                  # by a QueuedStream in front of this one
        self._last_robot_stamp: int | None = None
        self._scene_due = 0.0
        self._scene_pending = False
        self._time_sent = -1
        self._stats_due = time.monotonic() + STATS_PERIOD
        self._subscribers: dict[int, int] = {}   # channel id -> subscribed clients
        self._lock = threading.Lock()

    def configure(self, config: WorldConfig, scene_rate: float, path_length: float) -> None:
        """(Re)build the scene for a field and its pacing; the paths start over."""
        self.builder = SceneBuilder(config, path_length)
        self.scene_period = 1.0 / scene_rate
        self.period_ns = round(config.control_period * 1e9)

    # -- subscriptions (called from the SDK's threads) ----------------------------------

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        with self._lock:
            self._subscribers[channel.id] = self._subscribers.get(channel.id, 0) + 1

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        with self._lock:
            self._subscribers[channel.id] = max(self._subscribers.get(channel.id, 0) - 1, 0)

    def wanted(self) -> set[str]:
        """
        Graph topics some client listens to, with what the scene needs when it is watched.

        The odometry is wanted whenever anything is: the robot's stamps are the view's
        clock, and a view that listens to both counts as a reader of the sim's state
        (``--view-wait`` makes the sim's first state wait for it, as for a recorder).
        """
        with self._lock:
            watched = {cid for cid, count in self._subscribers.items() if count}
        topics = {topic for topic, channel in self.channels.items() if channel.id() in watched}
        roles = self.roles
        needs = ((self.scene_channel, roles), (self.tf_channel, roles),
                 (self.episodes_channel, [roles.episode]),
                 (self.diagnostics_channel, [roles.episode]))
        for channel, sources in needs:
            if channel.id() in watched:
                topics.update(sources)
        if watched:
            topics.update((roles.robot, roles.ball))
        topics.discard('')
        return topics

    def forget_gaps(self) -> None:
        """Forget the last stamp: the odometry subscription restarts, a gap is no loss."""
        self._last_robot_stamp = None

    # -- messages -----------------------------------------------------------------------

    def handle(self, topic: str, data: bytes, log_time: int | None = None,
               forward: bool = True) -> None:
        """
        Forward one message as it is and feed the scene; never raises on bad bytes.

        ``forward=False`` only feeds the scene (a bag's still frame after a seek).
        """
        self.received[topic] = self.received.get(topic, 0) + 1
        try:
            log_time = self._feed(topic, data, log_time, forward)
        except (MessageError, UnicodeDecodeError):
            self.undecodable += 1
            log_time = self.clock_ns if log_time is None else log_time
        channel = self.channels.get(topic)
        if channel is not None and forward:
            channel.log(data, log_time=log_time)
            self.forwarded += 1

    def _feed(self, topic: str, data: bytes, log_time: int | None, forward: bool) -> int:
        roles = self.roles
        if topic == roles.robot:
            stamp = cdr.odometry_stamp(data)
            log_time = stamp if log_time is None else log_time
            self._count_gap(stamp)
            x, y, qx, qy, qz, qw, linear, _, angular = cdr.decode_odometry(data)
            self._scene_pending |= self.builder.robot(log_time, x, y, qx, qy, qz, qw,
                                                      state_ns=stamp)
            if forward and self.wheels_channel.has_sinks():
                self._log_wheels(linear, angular, log_time)
        elif topic == roles.ball:
            stamp = cdr.odometry_stamp(data)
            log_time = stamp if log_time is None else log_time
            x, y, *_ = cdr.decode_odometry(data)
            self._scene_pending |= self.builder.ball(log_time, x, y, state_ns=stamp)
        elif topic == roles.angle:
            self.builder.command(cdr.decode_float64(data))
        elif topic == roles.episode:
            _, values = cdr.diagnostic_status(data)
            self.builder.new_episode(episode_stamp(values))
            if forward:
                self._log_episode(data, values, self.clock_ns if log_time is None else log_time)
        if log_time is None:
            return self.clock_ns
        self.clock_ns = max(self.clock_ns, log_time)
        return log_time

    def _log_wheels(self, linear: float, angular: float, log_time: int) -> None:
        try:
            right, left = twist_to_wheels(linear, angular, self.builder.config.wheel_separation)
        except ConfigError:
            self.undecodable += 1
            return
        self.wheels_channel.log({'right': float(right), 'left': float(left)},
                                log_time=log_time)

    def _log_episode(self, data: bytes, values: dict[str, str], log_time: int) -> None:
        success = int(is_true(values.get('success')))
        self.successes.append(success)
        record = {'success': success,
                  'success_rate': sum(self.successes) / len(self.successes)}
        for key, kind in (('episode', int), ('return', float), ('steps', int)):
            try:
                record[key] = kind(values[key])
            except (KeyError, ValueError):
                pass
        self.episodes_channel.log(record, log_time=log_time)
        self.diagnostics_channel.log(cdr.diagnostic_array(log_time, data), log_time=log_time)

    def _count_gap(self, stamp: int) -> None:
        last, self._last_robot_stamp = self._last_robot_stamp, stamp
        if last is not None and self.period_ns and stamp > last + self.period_ns:
            self.states_missed += round((stamp - last) / self.period_ns) - 1

    def tick(self, force: bool = False) -> None:
        """Send the scene (at most ``scene_rate`` Hz, or now if ``force``) and the stats."""
        now = time.monotonic()
        if force or now >= self._scene_due:
            self._scene_due = now + self.scene_period
            if self._scene_pending:
                self._scene_pending = False
                if self.scene_channel.has_sinks():
                    self.scene_channel.log(self.builder.scene(), log_time=self.clock_ns)
                if self.tf_channel.has_sinks():
                    self.tf_channel.log(self.builder.transforms(), log_time=self.clock_ns)
            if self.server is not None and self.clock_ns != self._time_sent:
                self._time_sent = self.clock_ns
                self.server.broadcast_time(self.clock_ns)
        if now >= self._stats_due:
            self._stats_due = now + STATS_PERIOD
            self.stats_channel.log(self.stats(), log_time=self.clock_ns)

    def stats(self) -> dict[str, Any]:
        return {'received': dict(self.received), 'forwarded': self.forwarded,
                'dropped': self.dropped, 'states_missed': self.states_missed,
                'undecodable': self.undecodable, 'sim_time_ns': self.clock_ns}

    def summary(self) -> str:
        return (f'{sum(self.received.values())} messages received, {self.forwarded} '
                f'forwarded, {self.dropped} dropped by the queue, {self.states_missed} '
                f'states missed, {self.undecodable} undecodable')


class QueuedStream:
    """
    A bounded queue and a thread in front of a :class:`ViewStream`.

    :meth:`push` only appends (any thread, O(1), no lock, no wake-up); when the queue is
    full the oldest message goes and ``stream.dropped`` counts it. The thread takes what
    queued every ``poll`` s of wall time, forwards it, builds the scene and ticks: a few
    hundred wake-ups a second whatever the graph's rate, instead of one per message.
    """

    def __init__(self, stream: ViewStream, size: int = 1000, poll: float = FORWARD_POLL):
        self.stream = stream
        self.queue: deque[tuple[str, bytes]] = deque(maxlen=size)
        self.poll = poll
        self._wake = threading.Event()  # set only to stop
        self._stopping = False
        self._thread = threading.Thread(target=self._run, name='view-forwarder', daemon=True)
        self._thread.start()

    def push(self, topic: str, data: bytes) -> None:
        queue = self.queue
        if len(queue) == queue.maxlen:
            self.stream.dropped += 1
        queue.append((topic, data))

    def pusher(self, topic: str) -> Callable[[bytes], None]:
        """Return a raw-subscription callback that queues the bytes of ``topic``."""
        return lambda data: self.push(topic, data)

    def _run(self) -> None:
        handle, queue = self.stream.handle, self.queue
        while not self._stopping:
            self._wake.wait(self.poll)
            # What is queued now, then a tick: a busy producer cannot starve the scene.
            for _ in range(len(queue)):
                handle(*queue.popleft())
            self.stream.tick()
        while queue:  # what came before close()
            handle(*queue.popleft())
        self.stream.tick(force=True)  # and the scene of its last states

    def close(self) -> None:
        """Stop the thread after what is queued has been forwarded."""
        self._stopping = True
        self._wake.set()
        self._thread.join(timeout=5.0)
