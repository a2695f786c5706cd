"""
learner_node: the Q-learning agent of the core (:class:`~pulltoy_ros.core.agent.Agent`).

Subscribes ``robot/odom``, ``ball/odom`` (paired by stamp), ``goal/pose`` and
``own_goal/pose`` (latched; the learner acts once the goal is known and warns if it is not
where its own world parameters put it). Publishes ``pulltoy/angle`` (Float64, phi_f),
``learner/reward`` (Float64, every step) and ``learner/episode``
(diagnostic_msgs/DiagnosticStatus, keys episode, return, steps, success, epsilon, mode,
task, and stamp_ns: the stamp of the episode's last state). The odometry and the angle,
every step's messages, come in and go out as serialized bytes (:mod:`pulltoy_ros.msgs.cdr`).
At an episode's end it publishes no angle, calls ``reset`` (call_async in a reentrant
group), then publishes the summary; it acts again on the first state stamped at or after
the ``stamp_ns`` that the sim's reset answer names, so the lockstep handshake survives the
reset.

``mode``: ``train`` (learn online), ``eval`` (greedy, from ``table``), ``pulltoy`` (the
baseline: head straight for the ball, no table). With ``table`` set, training resumes from
the file if it exists and saves it atomically every ``save_every`` episodes and on
shutdown. After ``episodes`` finished episodes (0: no limit) the node stops resetting.
A table trained on another robot than ``robot`` is refused by name unless
``allow_other_robot`` is true; saved tables record ``robot``.

Faults: odometry that is not finite, far outside the field (beyond twice its half size,
or faster than ten times ``max_wheel_speed``) or not in frame ``field`` makes the learner
repeat its last angle; a goal pose that is not finite or not in ``field`` is ignored;
each with a throttled warning. A pair stamped before the last state means that sim time
went back (a restarted sim): the episode in flight is dropped and the learner starts over
from that state. Without a new state for ``WAIT_PERIOD`` s it says what it waits for,
every ``WAIT_PERIOD`` s, and asks ``reset`` again when an answer is that late, or sends
its last angle again (a lockstep command lost to a dead or not yet matched sim).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from pathlib import Path
import time

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np
from pulltoy_ros.core.agent import Agent, Mode
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.errors import ConfigError, QTableError
from pulltoy_ros.core.qtable import load_table
from pulltoy_ros.core.world import WorldConfig
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.cdr_kernels import OdometryPairDecoder
from pulltoy_ros.msgs.convert import cdr_to_state, FIELD_FRAME, reset_stamp
from pulltoy_ros.msgs.errors import MessageError
from pulltoy_ros.nodes.base import (
    any_value, EPISODE_QOS, HeldPublisher, LATCHED_QOS, ListenedPublisher, main_of, non_negative,
    non_negative_finite, one_of, Param, ParameterNode, steady_clock, STREAM_QOS, WARN_PERIOD,
    world_config, world_config_reason, world_parameters)
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.task import Future
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

TRAINER_ONLY = {'num_worlds', 'eval_every', 'eval_starts', 'eval_seed', 'episodes'}
GOAL_TOLERANCE = 1e-6  # m
WAIT_PERIOD = 2.0  # s without a new state before the learner says what it waits for
SPEED_FACTOR = 10.0  # odometry faster than this x max_wheel_speed is not from a sim
STATE_NAMES = ('robot x', 'robot y', 'robot yaw', 'V_right', 'V_left', 'ball x', 'ball y',
               'ball vx', 'ball vy')
FRAME = cdr.frame_id_field(FIELD_FRAME)  # header.frame_id of the sim's messages, serialized
STAMP_BYTES = slice(cdr.ENCAPSULATION, cdr.ENCAPSULATION + 8)  # header.stamp, serialized
LEARNER_DEFAULTS = LearnerArgs()
OK = DiagnosticStatus.OK[0]  # the level, a byte


def learner_parameters() -> dict[str, Param]:
    """Return a :class:`Param` per node-relevant :class:`LearnerArgs` field."""
    table = {}
    for field in dataclasses.fields(LearnerArgs):
        if field.name in TRAINER_ONLY:
            continue
        default = getattr(LEARNER_DEFAULTS, field.name)
        if isinstance(default, enum.Enum):  # a choice field: declared as its plain string
            default = default.value
        elif isinstance(default, tuple):
            default = [float(v) for v in default]
        if isinstance(default, float):
            check = non_negative_finite
        elif isinstance(default, int):
            check = non_negative
        else:
            check = any_value
        table[field.name] = Param(default, f'LearnerArgs.{field.name}', check)
    return table


def state_bounds(config: WorldConfig) -> tuple[float, ...]:
    """Largest magnitude of each state entry a sim of ``config`` can publish, with margin."""
    speed = SPEED_FACTOR * config.max_wheel_speed
    return (config.field_length, config.field_width, math.inf, speed, speed,
            config.field_length, config.field_width, speed, speed)


def implausible(state: np.ndarray, bounds: tuple[float, ...]) -> str | None:
    """Why a finite state cannot come from the sim (far off the field, too fast), or None."""
    # On floats: nine comparisons every step, a third of the numpy calls' cost.
    for name, value, bound in zip(STATE_NAMES, state.tolist(), bounds):
        if abs(value) > bound:
            return (f'odometry has {name} = {value!r}, beyond +-{bound!r} '
                    '(twice the field, or ten times max_wheel_speed)')
    return None


def frame_reason(data: bytes, topic: str) -> str | None:
    """Why a serialized Odometry is not in frame ``field``, or None."""
    if cdr.in_frame(data, FRAME):
        return None
    return f'{topic} has frame_id {cdr.header_frame_id(data)!r}, expected {FIELD_FRAME!r}'


@dataclasses.dataclass(slots=True)
class LearnerLoop:
    """What the learner keeps between callbacks: the latest odometry, the reset handshake."""

    # Serialized Odometry (raw subscriptions: decoding two rclpy messages per step cost
    # more than the agent's step); msgs.cdr reads the few fields used.
    robot: bytes | None = None
    ball: bytes | None = None
    goal_known: bool = False
    last_stamp: int = -1         # ns, of the last state acted on
    min_stamp: int = 0           # ns: a state stamped before it is older than the last reset
    awaiting_reset: bool = False
    reset_future: Future | None = None
    reset_sent: float = 0.0      # time.monotonic() of the pending reset request
    state_time: float = dataclasses.field(default_factory=time.monotonic)  # of the last state
    last_angle: float = 0.0      # phi_f last published
    done_episodes: int = 0       # finished since start-up (what ``episodes`` limits)


class LearnerNode(ParameterNode):
    """Odometry in, angle out, Q-learning in between; see the module docstring."""

    PARAMETERS = {
        **world_parameters(),
        **learner_parameters(),
        'mode': Param('train', 'train, eval (greedy from table) or pulltoy (baseline)',
                      one_of(*Mode)),
        'episodes': Param(0, 'stop after this many episodes (0: no limit)', non_negative),
        'table': Param('', 'Q-table .npz to resume from and save to ("": none)'),
        'save_every': Param(100, 'episodes between table saves (0: only on shutdown)',
                            non_negative),
        'allow_other_robot': Param(False, 'use a table trained on another robot than robot'),
    }

    def __init__(self, **kwargs):
        super().__init__('learner_node', **kwargs)
        self._configure_world()
        self.agent = self._make_agent()
        self.loop = LearnerLoop()
        self.angle_pub = HeldPublisher(self, Float64, 'pulltoy/angle')
        self.reward_pub = ListenedPublisher(self, Float64, 'learner/reward')
        self.episode_pub = self.create_publisher(DiagnosticStatus, 'learner/episode', EPISODE_QOS)
        self.robot_sub = self.create_subscription(Odometry, 'robot/odom', self.on_robot,
                                                  STREAM_QOS, raw=True)
        self.ball_sub = self.create_subscription(Odometry, 'ball/odom', self.on_ball, STREAM_QOS,
                                                 raw=True)
        self.goal_sub = self.create_subscription(PoseStamped, 'goal/pose', self.on_goal,
                                                 LATCHED_QOS)
        self.own_goal_sub = self.create_subscription(PoseStamped, 'own_goal/pose',
                                                     self.on_own_goal, LATCHED_QOS)
        self.reset_client = self.create_client(Trigger, 'reset',
                                               callback_group=ReentrantCallbackGroup())
        self.wait_timer = self.create_timer(WAIT_PERIOD, self.on_wait_timer,
                                            clock=steady_clock())

    def _make_agent(self) -> Agent:
        args = LearnerArgs.from_mapping(self.values)
        mode = Mode(self.values['mode'])
        path = self.values['table']
        if path and Path(path).exists():
            agent = Agent.load(path, args, self.world, mode, self.values['allow_other_robot'])
            self.get_logger().info(f'resumed {path} after {agent.episodes} episodes')
            return agent
        if mode is Mode.EVAL:
            raise ConfigError(f'mode eval needs an existing table file, got {path!r}')
        return Agent(args, self.world, mode=mode)

    def _configure_world(self) -> None:
        self.world = world_config(self.values)
        self.bounds = state_bounds(self.world)
        self.decoder = OdometryPairDecoder(self.world.wheel_separation, self.bounds)

    # -- inputs -----------------------------------------------------------------------

    def on_goal(self, msg: PoseStamped) -> None:
        if self._check_goal(msg, self.world.opponent_goal, 'goal/pose'):
            self.loop.goal_known = True
            self.try_step()

    def on_own_goal(self, msg: PoseStamped) -> None:
        self._check_goal(msg, self.world.own_goal, 'own_goal/pose')

    def _check_goal(self, msg: PoseStamped, expected: tuple[float, float], topic: str) -> bool:
        """Warn about a goal pose that is unusable (False) or not where expected."""
        position = msg.pose.position
        if msg.header.frame_id != FIELD_FRAME or not np.isfinite([position.x, position.y]).all():
            self.get_logger().warning(
                f'{topic} ignored: frame_id {msg.header.frame_id!r} (expected '
                f'{FIELD_FRAME!r}), position ({position.x}, {position.y})',
                throttle_duration_sec=WARN_PERIOD)
            return False
        error = max(abs(position.x - expected[0]), abs(position.y - expected[1]))
        if error > GOAL_TOLERANCE:
            self.get_logger().warning(
                f'{topic} at ({msg.pose.position.x}, {msg.pose.position.y}) but my world '
                f'parameters put it at {expected}: give both nodes the same field constants')
        return True

    def on_robot(self, data: bytes) -> None:
        self.loop.robot = data
        self.try_step()

    def on_ball(self, data: bytes) -> None:
        self.loop.ball = data
        self.try_step()

    def _stamp(self, data: bytes) -> int | None:
        try:
            return cdr.odometry_stamp(data)
        except MessageError as error:
            self.get_logger().warning(f'odometry ignored: {error}',
                                      throttle_duration_sec=WARN_PERIOD)
            return None

    # -- stepping ---------------------------------------------------------------------

    def try_step(self) -> None:
        """Act on the odometry pair if it is complete, new, and of the running episode."""
        loop = self.loop
        robot, ball = loop.robot, loop.ball
        # A pair shares its stamp: compared as bytes, the first of the two costs no decoding.
        if (robot is None or ball is None or not loop.goal_known
                or robot[STAMP_BYTES] != ball[STAMP_BYTES]):
            return
        stamp = self._stamp(robot)
        if stamp is None:
            return
        if stamp < loop.last_stamp and not self.finished:
            self.get_logger().warning(
                f'odometry stamped {stamp} ns, before the last state ({loop.last_stamp} ns): '
                'sim time went back (a restarted sim?); dropping the episode in flight and '
                'starting over from this state', throttle_duration_sec=WARN_PERIOD)
            self.start_over()
        if (loop.awaiting_reset or stamp <= loop.last_stamp or stamp < loop.min_stamp
                or self.finished):
            return
        loop.last_stamp = stamp
        loop.state_time = time.monotonic()
        result = self.decoder.step(robot, ball, self.agent)  # the sim's pair: one call
        if result is None:
            try:
                state = self._state(robot, ball)
            except ValueError as error:
                self.get_logger().warning(f'holding the last angle: {error}',
                                          throttle_duration_sec=WARN_PERIOD)
                self.angle_pub.publish(cdr.encode_float64(loop.last_angle))
                return
            result = self.agent.step(state)
        if self.reward_pub.listeners:  # nobody listening: skip the work
            self.reward_pub.publish(Float64(data=result.reward))
        if result.done:
            self.end_episode()
        else:
            loop.last_angle = result.angle
            self.angle_pub.publish(cdr.encode_float64(result.angle))
            self.agent.draw_ahead()  # off the loop's path: the angle is out

    def _state(self, robot: bytes, ball: bytes) -> np.ndarray:
        """Return the state of an odometry pair; ValueError if it cannot come from the sim."""
        reason = frame_reason(robot, 'robot/odom') or frame_reason(ball, 'ball/odom')
        if reason:
            raise ValueError(reason)
        state = cdr_to_state(robot, ball, self.world)
        reason = implausible(state, self.bounds)
        if reason:
            raise ValueError(reason)
        return state

    def start_over(self) -> None:
        """Forget the episode in flight and any pending reset (sim time went back)."""
        self.agent.abandon()
        loop = self.loop
        if loop.reset_future is not None:
            self.reset_client.remove_pending_request(loop.reset_future)
            loop.reset_future = None
        loop.awaiting_reset = False
        loop.last_stamp = -1
        loop.min_stamp = 0

    def on_wait_timer(self) -> None:
        """Say what the learner waits for; ask ``reset`` again if its answer is late."""
        loop = self.loop
        age = time.monotonic() - loop.state_time
        if self.finished or age < WAIT_PERIOD:
            return
        publishers = self.robot_sub.get_publisher_count()
        if not loop.goal_known:
            what = 'goal/pose'
        elif loop.awaiting_reset:
            what = 'the answer of reset'
        else:
            what = 'the next robot/odom and ball/odom'
        self.get_logger().warning(f'waiting for the sim: no new state for {age:.1f} s, '
                                  f'waiting for {what} ({publishers} robot/odom publisher(s))')
        late = time.monotonic() - loop.reset_sent >= WAIT_PERIOD
        if loop.awaiting_reset and late and self.reset_client.service_is_ready():
            self.get_logger().warning('asking reset again')
            self.request_reset()
        elif loop.goal_known and not loop.awaiting_reset and loop.last_stamp >= 0:
            # The command may have gone to a sim that died (or to a new one not matched
            # yet): a lockstep loop stalls for good without it. A paused sim holds one.
            self.get_logger().warning(f'sending the last angle {loop.last_angle!r} again')
            self.angle_pub.publish(cdr.encode_float64(loop.last_angle))

    def request_reset(self) -> None:
        if self.loop.reset_future is not None:
            self.reset_client.remove_pending_request(self.loop.reset_future)
        self.loop.reset_sent = time.monotonic()
        self.loop.reset_future = self.reset_client.call_async(Trigger.Request())
        self.loop.reset_future.add_done_callback(self.on_reset_done)

    @property
    def finished(self) -> bool:
        return 0 < self.values['episodes'] <= self.loop.done_episodes

    def end_episode(self) -> None:
        self.loop.done_episodes += 1
        if not self.finished:
            self.loop.awaiting_reset = True
            self.request_reset()
            # Asked after the request, which waits for nothing: the sim starts sooner.
            if not self.reset_client.service_is_ready():
                self.get_logger().warning('reset service not available; waiting for it',
                                          throttle_duration_sec=WARN_PERIOD)
        # While the sim resets. The summary names its last state's stamp: a recording
        # splits episodes there, whether it arrives before the next start state or after.
        self.episode_pub.publish(self.episode_status())
        every = self.values['save_every']
        if every and self.agent.episodes % every == 0:
            self.save()  # a table file: the sim starts the next episode meanwhile
        if self.finished:
            self.get_logger().info(f'{self.loop.done_episodes} episodes done; idle')
            self.save()

    def on_reset_done(self, future) -> None:
        if future is not self.loop.reset_future:
            return  # answer to a request given up on
        self.loop.reset_future = None
        response = future.result()
        stamp = reset_stamp(response.message)
        self.loop.min_stamp = self.loop.last_stamp + 1 if stamp is None else stamp
        self.loop.awaiting_reset = False
        self.try_step()

    def episode_status(self) -> bytes:
        """Return the serialized DiagnosticStatus of the last episode (cheaper than the object)."""
        episode = self.agent.last_episode
        values = {'episode': episode.episode, 'return': episode.ret, 'steps': episode.steps,
                  'success': episode.success, 'epsilon': self.agent.epsilon,
                  'mode': self.values['mode'], 'task': self.values['task'],
                  'stamp_ns': self.loop.last_stamp}
        return cdr.encode_diagnostic_status(
            OK, f'{self.get_name()}/episode',
            f'episode {episode.episode}: {"success" if episode.success else "failure"}',
            {key: str(value) for key, value in values.items()})

    def save(self) -> None:
        if self.values['table'] and self.agent.mode is Mode.TRAIN:
            self.agent.save(self.values['table'])

    def destroy_node(self) -> None:
        self.save()
        super().destroy_node()

    # -- parameters -------------------------------------------------------------------

    def check_values(self, values) -> str | None:
        try:
            args = LearnerArgs.from_mapping(values)
        except ConfigError as error:
            return str(error)
        path = values['table']
        if path and Path(path).exists():
            try:  # a table file that does not fit is refused, never written over
                load_table(path, args, values['robot'], values['allow_other_robot'])
            except QTableError as error:
                return str(error)
        return world_config_reason(values)

    def apply(self, names: set[str]) -> None:
        if names <= {'episodes', 'save_every', 'allow_other_robot'}:
            return
        if names == {'table'}:
            if Path(self.values['table']).is_file():  # resume from it, as at start-up
                self.agent = self._make_agent()
            return
        self._configure_world()
        mode = Mode(self.values['mode'])
        try:  # same problem shape: keep what was learned
            args = LearnerArgs.from_mapping(self.values)
            agent = Agent(args, self.world, self.agent.table, mode)
            agent.episodes = self.agent.episodes
        except ConfigError:
            agent = self._make_agent()
        self.agent = agent  # the episode in flight is dropped


main = main_of(LearnerNode)

if __name__ == '__main__':
    main()
