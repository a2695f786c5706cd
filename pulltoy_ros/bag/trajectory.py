"""
Write an in-process trajectory (one World state per step) as a bag of the graph's topics.

The experiments run the core in-process; :func:`write_trajectory` turns their episodes
into the bag that a lockstep run of the node graph would have recorded, with the same
message conversions (:mod:`pulltoy_ros.msgs.convert`), so that ``pulltoy analyze``
of it gives the experiment's numbers. Per step ``t`` of an episode, at sim time
``t * control_period`` after the previous one: ``/clock``, ``robot/odom``,
``ball/odom``, then (except after the last state) ``pulltoy/angle``, ``cmd_vel`` and
``learner/reward``; after an episode's last state, one ``learner/episode``; the goals
once at the start. Log and publish times are the sim time (int ns).
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any, Iterable, NamedTuple

import numpy as np

from pulltoy_ros.bag import qos
from pulltoy_ros.bag import topics as t
from pulltoy_ros.bag.writer import BagWriter
from pulltoy_ros.core.control import limit_wheels, wheels_to_twist
from pulltoy_ros.core.world import STATE_SIZE, V_LEFT, V_RIGHT, WorldConfig


class Episode(NamedTuple):
    """
    One episode of an in-process run.

    ``states`` has shape (steps + 1, 9) (the start, then the state after each step);
    ``angles`` (steps,) is the commanded ``pulltoy/angle``; ``rewards`` (steps,);
    ``info`` the ``learner/episode`` key/values (episode, return, steps, success, and the
    convention keys of docs/bags.md such as controller, cell_angle, cell_distance);
    ``commands`` (steps, 2) the commanded wheel speeds (right, left) that go to
    ``cmd_vel`` after the wheel limit. Without them ``cmd_vel`` is the wheel speeds each
    step reached, which are the commands only on a robot with instant wheels.
    """

    states: np.ndarray
    angles: np.ndarray | None = None
    rewards: np.ndarray | None = None
    info: dict[str, Any] | None = None
    commands: np.ndarray | None = None


def run_metadata(config: WorldConfig, **values: Any) -> dict[str, str]:
    """Return the ``pulltoy`` metadata record: robot, world constants, ``values`` as text."""
    metadata = {'robot': config.robot, 'world_config': json.dumps(dataclasses.asdict(config))}
    metadata.update({key: str(value) for key, value in values.items()})
    return metadata


def _text(value: Any) -> str:
    if isinstance(value, (bool, np.bool_)):
        return 'true' if value else 'false'
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def episode_status(info: dict[str, Any]) -> Any:
    """Return the ``learner/episode`` DiagnosticStatus of an episode's key/values."""
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
    return DiagnosticStatus(level=DiagnosticStatus.OK, name='learner',
                            message='episode finished',
                            values=[KeyValue(key=str(k), value=_text(v)) for k, v in info.items()])


def write_trajectory(path: str | os.PathLike, episodes: Iterable[Episode],
                     config: WorldConfig | None = None, metadata: dict[str, Any] | None = None,
                     start_ns: int = 0, **writer_options: Any) -> Path:
    """
    Write ``episodes`` to a new bag at ``path``; ``metadata`` goes to the run record.

    ``writer_options`` go to :class:`BagWriter` (``chunk_size``, ``compress``).
    """
    from geometry_msgs.msg import Twist
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64

    from pulltoy_ros.msgs.convert import goal_pose, state_to_odometry, time_msg

    config = config or WorldConfig()
    period_ns = round(config.control_period * 1e9)
    with BagWriter(path, metadata=run_metadata(config, **(metadata or {})),
                   **writer_options) as writer:
        latched = [qos.default_profile('transient_local', 1)]
        # Recorded names are absolute, as rosbag2 and the recorder write them.
        channels = {name: writer.add_topic(t.absolute(name), type_name,
                                           latched if name in t.LATCHED_TOPICS else None)
                    for name, type_name in t.GRAPH_TOPICS.items() if name != t.MARKERS}

        def write(topic: str, msg: Any, stamp: int) -> None:
            writer.write(channels[topic], serialize_message(msg), stamp, stamp)

        write(t.GOAL_POSE, goal_pose(config.opponent_goal, start_ns), start_ns)
        write(t.OWN_GOAL_POSE, goal_pose(config.own_goal, start_ns), start_ns)
        stamp = start_ns
        for number, episode in enumerate(episodes):
            states = np.asarray(episode.states, dtype=float)
            if states.ndim != 2 or states.shape[1] != STATE_SIZE or len(states) < 1:
                raise ValueError(f'episode {number}: states must have shape (steps + 1, '
                                 f'{STATE_SIZE}), got {states.shape}')
            steps = len(states) - 1
            for step, state in enumerate(states):
                write(t.CLOCK, Clock(clock=time_msg(stamp)), stamp)
                robot, ball = state_to_odometry(state, config, stamp)
                write(t.ROBOT_ODOM, robot, stamp)
                write(t.BALL_ODOM, ball, stamp)
                if step < steps:
                    if episode.angles is not None:
                        write(t.ANGLE, Float64(data=float(episode.angles[step])), stamp)
                    if episode.commands is None:
                        wheels = states[step + 1, [V_RIGHT, V_LEFT]]
                    else:
                        wheels = limit_wheels(*episode.commands[step], config.max_wheel_speed)
                    linear, angular = wheels_to_twist(*wheels, config.wheel_separation)
                    command = Twist()
                    command.linear.x = float(linear)
                    command.angular.z = float(angular)
                    write(t.CMD_VEL, command, stamp)
                    if episode.rewards is not None:
                        write(t.REWARD, Float64(data=float(episode.rewards[step])), stamp)
                    stamp += period_ns
            info = {'episode': number, 'steps': steps, 'stamp_ns': stamp}  # as learner_node
            if episode.rewards is not None:
                info['return'] = float(np.sum(episode.rewards))
            info.update(episode.info or {})
            write(t.EPISODE, episode_status(info), stamp)
            stamp += period_ns
    return Path(path)
