"""
sim_node: one soccer world (the core's :class:`World` with N = 1) on ROS topics.

Publishes ``robot/odom``, ``ball/odom`` (nav_msgs/Odometry, frame ``field``),
``goal/pose`` and ``own_goal/pose`` (PoseStamped, latched), ``/clock`` and
``field/markers``; subscribes ``cmd_vel`` (Twist); serves ``reset`` (Trigger) and
``pause`` (SetBool). The odometry and cmd_vel, every step's messages, go out and come in
as serialized bytes (:mod:`pulltoy_ros.msgs.cdr`). Every stamp is sim time:
``steps * control_period``. Under a namespace, ``-r /clock:=clock`` gives the graph its
own ``<namespace>/clock``.

Real time (``lockstep: false``): a steady timer steps the world at ``rate`` Hz with the
latest command, zero once no command came for ``cmd_timeout`` s. Lockstep: the state is
published, the world steps only when the next ``cmd_vel`` arrives, so the graph runs as
fast as DDS allows and every run is reproducible. The first state goes out once the odom
subscribers and a ``cmd_vel`` publisher are matched (and again whenever another odom
subscriber matches, and every ``RESEND_PERIOD`` s until a ``cmd_vel`` or ``reset``
answers it; ``start_paused`` defers it until ``pause`` false, so that observers can match
first); ``reset`` publishes the new start state and returns ``stamp_ns=<its stamp>`` in
its message, so a learner can tell it from older states.
"""

from __future__ import annotations

import dataclasses
import time

from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
import numpy as np
from pulltoy_ros.core.control import require_finite, twist_to_wheels
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.world import Placement, Scenario, World
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.cdr_kernels import OdometryPairEncoder
from pulltoy_ros.msgs.convert import goal_pose, reset_message, time_msg
from pulltoy_ros.msgs.errors import MessageError
from pulltoy_ros.nodes.base import (
    LATCHED_QOS, length, ListenedPublisher, main_of, non_negative_finite, one_of, Param,
    ParameterNode, positive_finite, steady_clock, STREAM_QOS, WARN_PERIOD, world_config,
    world_config_reason, world_parameters)
from pulltoy_ros.nodes.markers import field_markers, update_markers
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

MATCH_POLL = 0.02  # s between checks for the lockstep peers
# s a lockstep start state waits for an answer before it goes again; as the learner's
# WAIT_PERIOD, so that a copy goes to a lost peer, hardly ever to a slow one
RESEND_PERIOD = 2.0
# A command up to this x max_wheel_speed is not too fast: a limited one converted back and
# forth may round up.
SPEED_LIMIT = 1.0 + 1e-9


@dataclasses.dataclass(slots=True)
class SimLoop:
    """What the sim keeps between callbacks: sim time, the command, the lockstep handshake."""

    command_time: float = dataclasses.field(default_factory=time.monotonic)  # s, last cmd_vel
    paused: bool = False
    sim_ns: int = 0                            # every stamp: steps * control_period
    episode: int = 0                           # resets served
    command: tuple[float, float] = (0.0, 0.0)  # wheel speeds (m/s) the step timer applies
    pending_command: tuple[float, float] | None = None  # a lockstep cmd_vel held by a pause
    next_marker_ns: int = 0                    # sim time of the next field/markers
    # The lockstep start state (check_peers):
    peers_matched: bool = False
    listeners: int = 0          # matched odometry subscribers at the last check
    peer_joined: bool = False   # a peer (re)appeared since the state was last sent for it
    start_sent: float | None = None  # monotonic s of a start state not answered yet


class SimNode(ParameterNode):
    """The world on topics; see the module docstring."""

    PARAMETERS = {
        **world_parameters(),
        'scenario': Param('random', 'start of each episode',
                          one_of(*(s.value for s in Scenario))),
        'placement': Param([-0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                           'start for scenario "given": robot x y yaw, ball x y vx vy',
                           length(7)),
        'seed': Param(0, 'seed of the start draws (episode k gets the k-th draw)'),
        'lockstep': Param(False, 'step once per cmd_vel instead of on a timer'),
        'cmd_timeout': Param(1.0, 's without cmd_vel before the robot stops (0: never)',
                             non_negative_finite),
        'marker_period': Param(0.1, 'sim s between field/markers (0: none)',
                               non_negative_finite),
        'publish_clock': Param(True, 'publish sim time on /clock'),
        'start_paused': Param(False, 'start paused: nothing moves until pause(false)'),
        'lockstep_subscribers': Param(1, 'odometry subscribers that lockstep waits for before '
                                      'it sends a state (2: the learner and a recorder)',
                                      positive_finite),
    }

    def __init__(self, **kwargs):
        super().__init__('sim_node', **kwargs)
        self.world = World(world_config(self.values))
        self.rng = np.random.default_rng(self.values['seed'])
        self.loop = SimLoop(paused=self.values['start_paused'])
        self._start_episode()
        self.markers = field_markers(self.world.config)
        self.encoder = OdometryPairEncoder()
        self.robot_pub = self.create_publisher(Odometry, 'robot/odom', STREAM_QOS)
        self.ball_pub = self.create_publisher(Odometry, 'ball/odom', STREAM_QOS)
        self.goal_pub = self.create_publisher(PoseStamped, 'goal/pose',
                                              LATCHED_QOS)
        self.own_goal_pub = self.create_publisher(PoseStamped, 'own_goal/pose',
                                                  LATCHED_QOS)
        self.clock_pub = ListenedPublisher(self, Clock, '/clock')
        self.marker_pub = ListenedPublisher(self, MarkerArray, 'field/markers')
        self.cmd_sub = self.create_subscription(Twist, 'cmd_vel', self.on_cmd_vel, STREAM_QOS,
                                                raw=True)
        self.reset_srv = self.create_service(Trigger, 'reset', self.on_reset)
        self.pause_srv = self.create_service(SetBool, 'pause', self.on_pause)
        self.match_timer = self.create_timer(MATCH_POLL, self.check_peers, clock=steady_clock())
        self.step_timer = None
        self.apply({'lockstep'})
        self.publish_goals()

    # -- stepping ---------------------------------------------------------------------

    def _start_episode(self) -> None:
        scenario = Scenario.parse(self.values['scenario'])
        placement = Placement(*self.values['placement']) if scenario is Scenario.GIVEN else None
        self.world.reset(self.rng, scenario, placement=placement)

    def step(self, v_right: float, v_left: float) -> None:
        self.world.step(v_right, v_left)
        self.loop.sim_ns += self.period_ns
        self.publish_state()

    def publish_state(self, robot: bytes | None = None, ball: bytes | None = None) -> None:
        """Publish the state (serialized as ``robot`` and ``ball`` if given) at sim time."""
        loop = self.loop
        if robot is None:  # serialized by one compiled call: cheaper than message objects
            robot, ball = self.encoder.encode(self.world.state[:, 0], loop.sim_ns,
                                              self.world.config.wheel_separation)
        # Unheard topics are skipped: rclpy would serialize them for nobody. The clock goes
        # first: whatever answers the state (the learner, the end of a run) comes after it.
        if self.clock_pub.listeners and self.values['publish_clock']:
            self.clock_pub.publish(Clock(clock=time_msg(loop.sim_ns)))
        self.robot_pub.publish(robot)
        self.ball_pub.publish(ball)
        if (self.marker_pub.listeners and self.marker_period_ns
                and loop.sim_ns >= loop.next_marker_ns):
            loop.next_marker_ns = loop.sim_ns + self.marker_period_ns
            self.marker_pub.publish(update_markers(self.markers, self.world.state[:, 0],
                                                   time_msg(loop.sim_ns)))

    def publish_goals(self) -> None:
        self.goal_pub.publish(goal_pose(self.world.config.opponent_goal, self.loop.sim_ns))
        self.own_goal_pub.publish(goal_pose(self.world.config.own_goal, self.loop.sim_ns))

    def on_timer(self) -> None:
        if self.loop.paused:
            return
        timeout = self.values['cmd_timeout']
        age = time.monotonic() - self.loop.command_time
        self.step(*((0.0, 0.0) if timeout and age > timeout else self.loop.command))

    def check_peers(self) -> None:
        """
        Lockstep: publish the current state when the loop's peers (re)appear, until answered.

        A new odometry subscriber counts too: a learner restarted after a kill -9 joins
        while its dead predecessor is still matched (until its DDS lease runs out, 20 s)
        and would otherwise wait for a state that went to the dead one. The count is the
        sim's side of the match: a reader that matches the sim's writer later misses what
        was sent before (volatile QoS), and a learner that never got a state never acts.
        A copy changes nothing: the learner skips a stamp it has acted on. While paused, an
        edge is kept for after resuming: a learner that replaces a dead one during a pause,
        as the dead one's lease runs out, leaves the count where it was.
        """
        loop = self.loop
        listeners = min(self.robot_pub.get_subscription_count(),
                        self.ball_pub.get_subscription_count())
        matched = (listeners >= self.values['lockstep_subscribers']
                   and self.cmd_sub.get_publisher_count() > 0)
        loop.peer_joined |= not loop.peers_matched or listeners > loop.listeners
        loop.peers_matched = matched
        loop.listeners = listeners
        if loop.paused:
            return
        unanswered = (loop.start_sent is not None
                      and time.monotonic() - loop.start_sent >= RESEND_PERIOD)
        if matched and self.values['lockstep'] and (loop.peer_joined or unanswered):
            self.publish_state()
            self.get_logger().info(
                f'lockstep: state at {loop.sim_ns} ns sent to {listeners} odometry readers'
                + (' again: no cmd_vel answered it' if unanswered else ''))
            loop.start_sent = time.monotonic()
            loop.peer_joined = False

    # -- callbacks --------------------------------------------------------------------

    def on_cmd_vel(self, data: bytes) -> None:
        loop = self.loop
        loop.command_time = time.monotonic()
        lockstep = self.values['lockstep']
        if lockstep:
            loop.start_sent = None  # answered
            if not loop.paused:
                self.step_on(data)
                return
        loop.command = self.command_of(data)
        if lockstep:
            loop.pending_command = loop.command

    def step_on(self, data: bytes) -> None:
        """Lockstep: step on a cmd_vel and publish; one compiled call for a usable Twist."""
        loop = self.loop
        stamp = loop.sim_ns + self.period_ns
        stepped = self.encoder.step(data, self.world, stamp)
        if stepped is None:
            loop.command = self.command_of(data)  # a zero command, and the warning
            self.step(*loop.command)
            return
        loop.command = stepped.wheels
        loop.sim_ns = stamp
        self.publish_state(stepped.robot, stepped.ball)
        if self.too_fast(stepped.wheels):
            self.command_of(data)  # its warning

    def command_of(self, data: bytes) -> tuple[float, float]:
        """Return the wheel speeds a cmd_vel asks for; warn if unusable (zero) or too fast."""
        config = self.world.config
        try:
            linear, angular = cdr.decode_twist(data)
            right, left = twist_to_wheels(linear, angular, config.wheel_separation)
            command = (require_finite('wheel speeds', right), require_finite('wheel speeds', left))
        except (ConfigError, MessageError) as error:
            self.get_logger().warning(f'cmd_vel ignored, robot stopped: {error}',
                                      throttle_duration_sec=WARN_PERIOD)
            return 0.0, 0.0
        if self.too_fast(command):
            self.get_logger().warning(
                f'cmd_vel (linear.x {linear!r}, angular.z {angular!r}) asks for '
                f'wheel speeds {list(command)} m/s, beyond max_wheel_speed '
                f'{config.max_wheel_speed}: the world scales them down (ratio kept)',
                throttle_duration_sec=WARN_PERIOD)
        return command

    def too_fast(self, wheels: tuple[float, float]) -> bool:
        return max(map(abs, wheels)) > self.world.config.max_wheel_speed * SPEED_LIMIT

    def on_reset(self, request: Trigger.Request, response: Trigger.Response):
        loop = self.loop
        loop.episode += 1
        loop.start_sent = None  # answered; the new start goes to a learner that asked
        self._start_episode()
        loop.command = (0.0, 0.0)
        loop.pending_command = None
        loop.sim_ns += self.period_ns  # keeps stamps unique: the start is a new state
        self.publish_state()
        response.success = True
        response.message = reset_message(loop.episode, loop.sim_ns)
        return response

    def on_pause(self, request: SetBool.Request, response: SetBool.Response):
        loop = self.loop
        loop.paused = bool(request.data)
        if not loop.paused and loop.pending_command is not None:
            command, loop.pending_command = loop.pending_command, None
            self.step(*command)
        response.success = True
        response.message = 'paused' if loop.paused else 'running'
        return response

    # -- parameters -------------------------------------------------------------------

    def check_values(self, values) -> str | None:
        return world_config_reason(values)

    @property
    def period_ns(self) -> int:
        return round(self.world.config.control_period * 1e9)

    @property
    def marker_period_ns(self) -> int:
        return round(self.values['marker_period'] * 1e9)

    def apply(self, names: set[str]) -> None:
        self.world.config = world_config(self.values)
        if 'seed' in names:
            self.rng = np.random.default_rng(self.values['seed'])
        if names & {'field_length', 'field_width', 'goal_width', 'robot_size', 'ball_radius'}:
            self.markers = field_markers(self.world.config)
            self.publish_goals()
        if names & {'lockstep', 'rate'}:
            if self.step_timer is not None:
                self.destroy_timer(self.step_timer)
                self.step_timer = None
            if not self.values['lockstep']:
                self.step_timer = self.create_timer(self.world.config.control_period,
                                                    self.on_timer, clock=steady_clock())
            self.loop.peers_matched = False
            self.loop.start_sent = None


main = main_of(SimNode)

if __name__ == '__main__':
    main()
