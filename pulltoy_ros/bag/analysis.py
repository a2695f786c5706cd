"""
Per-episode figures of a recorded run, read from a bag in one streamed pass.

Only ``robot/odom``, ``ball/odom`` and ``learner/episode`` are decoded (vectorized CDR
reads, :mod:`pulltoy_ros.bag.cdr_columns`); the states are rebuilt as
:func:`pulltoy_ros.msgs.convert.odometry_to_state` does, and every criterion is the
core's (:class:`~pulltoy_ros.core.world.World`), so a bag written from an in-process run
gives that run's numbers. Episode ``k`` holds the states after the ``k-1``-th
``learner/episode`` message and up to the ``k``-th (by the sim time of the episode's last
state that each message names, else by the order they were logged); what follows the last
one is an incomplete episode. Run and episode labels follow the convention of docs/bags.md.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from pulltoy_ros.bag import cdr_columns
from pulltoy_ros.bag import topics as t
from pulltoy_ros.bag.errors import BagError
from pulltoy_ros.bag.reader import BagReader, Batch
from pulltoy_ros.bag.writer import RUN_METADATA
from pulltoy_ros.core.control import twist_to_wheels
from pulltoy_ros.core.geometry import quaternion_yaws, wrap_angle
from pulltoy_ros.core.robots import DEFAULT_ROBOT, ROBOT_BEFORE_PROFILES, robot_config, ROBOTS
from pulltoy_ros.core.world import (
    BALL_VX, BALL_VY, BALL_X, BALL_Y, ROBOT_X, ROBOT_Y, ROBOT_YAW, STATE_SIZE, V_LEFT,
    V_RIGHT, World, WorldConfig)
from pulltoy_ros.msgs import cdr
from pulltoy_ros.msgs.errors import MessageError

CRITERION_DEGREES = 30.0  # |phi| of eq. (1.5) and |theta| of eq. (1.6) at the catch
TRUE_WORDS = frozenset({'1', 'true', 'yes', 'y', 't'})


@dataclasses.dataclass
class EpisodeTrack:
    """One episode's states and figures; times in s, angles in degrees, lengths in m."""

    number: int
    info: dict[str, str]
    complete: bool
    stamps: np.ndarray                # int ns, header stamps of robot/odom
    states: np.ndarray                # (n, 9), the core's state vector
    steps: int = 0
    time_to_catch: float | None = None
    success: bool = False
    episode_return: float | None = None
    path_length: float = 0.0          # robot path up to the catch (all of it if none)
    smoothness: float = 0.0           # mean |change of yaw rate| per step, rad/s
    offense_angle: float | None = None
    defense_angle: float | None = None

    @property
    def offense_ok(self) -> bool:
        return self.offense_angle is not None and self.offense_angle < CRITERION_DEGREES

    @property
    def defense_ok(self) -> bool:
        return self.defense_angle is not None and self.defense_angle < CRITERION_DEGREES

    def summary(self) -> dict[str, Any]:
        return {'episode': self.number, 'complete': self.complete, 'steps': self.steps,
                'time_to_catch': self.time_to_catch, 'success': self.success,
                'return': self.episode_return, 'path_length': self.path_length,
                'smoothness': self.smoothness, 'offense_angle_deg': self.offense_angle,
                'offense_ok': self.offense_ok, 'defense_angle_deg': self.defense_angle,
                'defense_ok': self.defense_ok, 'info': self.info}


@dataclasses.dataclass
class RunAnalysis:
    """Everything :func:`analyze_bag` found in one bag."""

    path: Path
    metadata: dict[str, str]
    config: WorldConfig
    message_count: int
    topic_counts: dict[str, int]
    episodes: list[EpisodeTrack]
    learning: list[dict[str, Any]]
    warnings: list[str]
    damage: list[str] = dataclasses.field(default_factory=list)  # what --salvage skipped
    lost: dict[str, int] = dataclasses.field(default_factory=dict)  # topic -> messages

    @property
    def lost_count(self) -> int:
        return sum(self.lost.values())

    def summary(self) -> dict[str, Any]:
        complete = [e for e in self.episodes if e.complete]
        caught = [e.time_to_catch for e in complete if e.time_to_catch is not None]
        return {'path': str(self.path), 'metadata': self.metadata,
                'message_count': self.message_count, 'topic_counts': self.topic_counts,
                'episodes': len(complete),
                'success_rate': (sum(e.success for e in complete) / len(complete)
                                 if complete else None),
                'mean_time_to_catch': float(np.mean(caught)) if caught else None,
                'warnings': self.warnings, 'damage': self.damage, 'lost_messages': self.lost}


def is_true(text: str | None) -> bool:
    return text is not None and text.strip().lower() in TRUE_WORDS


def _number(text: str | None) -> float | None:
    """Return the finite number ``text`` spells, else None."""
    try:
        value = float(text) if text is not None else None
    except ValueError:
        return None
    return value if value is not None and math.isfinite(value) else None


def episode_stamp(values: dict[str, str]) -> int | None:
    """Return the stamp of the episode's last state a ``learner/episode`` names, else None."""
    text = values.get('stamp_ns')
    return int(text) if text is not None and text.isascii() and text.isdigit() else None


def _find(path: Path, recorded: dict[str, Any], wanted: str) -> str | None:
    hits = [name for name in recorded if t.matches(name, wanted)]
    if len(hits) > 1:
        raise BagError(f'{path}: several topics match {wanted}: {", ".join(sorted(hits))}; '
                       'analyze one namespace per bag')
    return hits[0] if hits else None


def world_config(path: Path, metadata: dict[str, str]) -> WorldConfig:
    """
    Return the run's WorldConfig from its metadata record.

    The recorded constants over those of the recorded ``robot``; a ``world_config``
    without one was recorded before robot profiles, on the ideal robot; a bag with
    neither gets the default robot.
    """
    text = metadata.get('world_config')
    try:
        values = json.loads(text) if text else {}
        if not isinstance(values, dict):
            raise TypeError(f'a JSON object was expected, not {type(values).__name__}')
        robot = metadata.get('robot') or values.get('robot') or (
            ROBOT_BEFORE_PROFILES if text else DEFAULT_ROBOT)
        base = robot_config(robot) if robot in ROBOTS else WorldConfig(robot=robot)
        known = {f.name for f in dataclasses.fields(WorldConfig)}
        return dataclasses.replace(base, **{k: v for k, v in values.items() if k in known})
    except (ValueError, TypeError, AttributeError) as error:
        raise BagError(f'{path}: metadata world_config is unusable ({error})') from None


def _concat(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    if not parts:
        return {}
    merged = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    order = np.argsort(merged['log_time'], kind='stable')
    return {key: value[order] for key, value in merged.items()}


def without_copies(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Drop odometry stamped as the message before it: a state sim_node sent again."""
    if not columns:
        return columns
    stamps = columns['stamp']
    keep = np.ones(len(stamps), dtype=bool)
    keep[1:] = stamps[1:] != stamps[:-1]
    return {key: value[keep] for key, value in columns.items()}


def states_from_odometry(robot: dict[str, np.ndarray], ball: dict[str, np.ndarray],
                         config: WorldConfig) -> np.ndarray:
    """(n, 9) states from decoded odometry columns, as ``odometry_to_state`` builds them."""
    states = np.empty((len(robot['x']), STATE_SIZE))
    states[:, ROBOT_X] = robot['x']
    states[:, ROBOT_Y] = robot['y']
    x, y, z, w = robot['qx'], robot['qy'], robot['qz'], robot['qw']
    states[:, ROBOT_YAW] = quaternion_yaws(x, y, z, w)
    states[:, V_RIGHT], states[:, V_LEFT] = twist_to_wheels(robot['vx'], robot['wz'],
                                                            config.wheel_separation)
    states[:, BALL_X] = ball['x']
    states[:, BALL_Y] = ball['y']
    states[:, BALL_VX] = ball['vx']
    states[:, BALL_VY] = ball['vy']
    return states


def measure(track: EpisodeTrack, config: WorldConfig) -> EpisodeTrack:
    """Fill in an episode's figures from its states, with the core's criteria."""
    states = track.states
    track.steps = max(len(states) - 1, 0)
    steps_text = track.info.get('steps')
    if track.complete and steps_text is not None and _number(steps_text) is not None:
        track.steps = int(float(steps_text))
    track.episode_return = _number(track.info.get('return'))
    if len(states) == 0:
        return track
    world = World(config, n=len(states))
    world.state = np.ascontiguousarray(states.T)
    caught = world.caught()
    if caught.any():
        first = int(np.argmax(caught))
        track.time_to_catch = (int(track.stamps[first]) - int(track.stamps[0])) / 1e9
        goal_x, goal_y = config.opponent_goal
        phi = world.bearing_from_centre(goal_x, goal_y)[first]
        track.offense_angle = math.degrees(abs(float(phi)))
        own_x, own_y = config.own_goal
        s = states[first]
        theta = wrap_angle(math.atan2(s[BALL_Y] - s[ROBOT_Y], s[BALL_X] - s[ROBOT_X])
                           - math.atan2(s[BALL_Y] - own_y, s[BALL_X] - own_x))
        track.defense_angle = math.degrees(abs(float(theta)))
    recorded = track.info.get('success')
    track.success = is_true(recorded) if recorded is not None else bool(caught.any())
    until = int(np.argmax(caught)) + 1 if caught.any() else len(states)
    track.path_length = float(np.hypot(np.diff(states[:until, ROBOT_X]),
                                       np.diff(states[:until, ROBOT_Y])).sum())
    yaw_rate = (states[:, V_RIGHT] - states[:, V_LEFT]) / config.wheel_separation
    track.smoothness = float(np.abs(np.diff(yaw_rate)).mean()) if len(states) > 1 else 0.0
    return track


def _decode(path: Path, batch: Batch, decoder):
    """Run one CDR decoder on a batch; its error becomes a BagError naming file and chunk."""
    try:
        return decoder(batch)
    except (BagError, MessageError) as error:
        raise BagError(f'{path}: chunk at byte {batch.chunk}: {error}') from None


def _episode_ends(batch: Batch) -> list[tuple[int, dict[str, str]]]:
    ends = []
    for log_time, start, length in zip(batch.log_time, batch.offset, batch.length):
        _, values = cdr.diagnostic_status(batch.data[start:start + length].tobytes())
        ends.append((int(log_time), values))
    return ends


def episode_numbers(ends: list[tuple[int, dict[str, str]]],
                    robot: dict[str, np.ndarray]) -> np.ndarray:
    """
    Return each state's episode: how many of the ``learner/episode`` ``ends`` come before it.

    By sim time where every end names the stamp of its episode's last state (``stamp_ns``)
    and sim time never goes back in the bag: then an end that reached the recorder after
    the next episode's start (two writers, no order between them) still ends its own. Else
    (older bags, a restarted sim) by log time: the order of arrival.
    """
    stamps = [episode_stamp(values) for _, values in ends]
    if (None not in stamps and np.all(np.diff(stamps) >= 0)
            and np.all(np.diff(robot['stamp']) >= 0)):
        return np.searchsorted(np.array(stamps, dtype=np.int64), robot['stamp'], side='left')
    return np.searchsorted(np.array([end[0] for end in ends], dtype=np.int64),
                           robot['log_time'], side='left')


def analyze_bag(path: str | os.PathLike, salvage: bool = False) -> RunAnalysis:
    """
    Read one bag and return its episodes and learning curve; raises BagError.

    ``salvage``: skip what is damaged (see :class:`BagReader`) and count, per analysed
    topic, the messages the summary lists but that could not be read.
    """
    path = Path(path)
    warnings: list[str] = []
    with BagReader(path, salvage=salvage) as reader:
        recorded = reader.topics
        robot_topic = _find(path, recorded, t.ROBOT_ODOM)
        ball_topic = _find(path, recorded, t.BALL_ODOM)
        missing = [name for name, found in ((t.ROBOT_ODOM, robot_topic),
                                            (t.BALL_ODOM, ball_topic)) if found is None]
        if missing:
            has = ', '.join(sorted(recorded)) or 'no topics'
            raise BagError(f'{path}: missing topic {" and ".join(missing)} (the bag has {has})')
        episode_topic = _find(path, recorded, t.EPISODE)
        if episode_topic is None:
            warnings.append(f'no {t.EPISODE} topic: the whole bag is one episode')
        wanted = [robot_topic, ball_topic] + ([episode_topic] if episode_topic else [])
        reader.require_cdr(wanted)
        metadata = reader.metadata.get(RUN_METADATA, {})
        config = world_config(path, metadata)
        odometry: dict[str, list[dict[str, np.ndarray]]] = {robot_topic: [], ball_topic: []}
        ends: list[tuple[int, dict[str, str]]] = []
        read = dict.fromkeys(wanted, 0)
        for batch in reader.batches(wanted):
            read[batch.topic] += len(batch.log_time)
            if batch.topic == episode_topic:
                ends += _decode(path, batch, _episode_ends)
            else:
                columns = _decode(path, batch, cdr_columns.odometry)
                columns['log_time'] = batch.log_time
                odometry[batch.topic].append(columns)
        counts = {name: info.count for name, info in recorded.items()}
        message_count = reader.message_count
        damage = list(reader.damage)
    lost = {topic: counts[topic] - read[topic] for topic in wanted
            if counts[topic] > read[topic]}
    # A lockstep sim sends a state again to a new or silent peer (docs/graph.md): one state.
    robot = without_copies(_concat(odometry[robot_topic]))
    ball = without_copies(_concat(odometry[ball_topic]))
    if not robot or not ball:
        raise BagError(f'{path}: no {t.ROBOT_ODOM} or {t.BALL_ODOM} messages to analyze')
    if len(robot['x']) != len(ball['x']):
        warnings.append(f'{len(robot["x"])} robot but {len(ball["x"])} ball odometry messages;'
                        ' pairing them in order')
        size = min(len(robot['x']), len(ball['x']))
        robot = {k: v[:size] for k, v in robot.items()}
        ball = {k: v[:size] for k, v in ball.items()}
    states = states_from_odometry(robot, ball, config)
    bad = ~np.isfinite(states).all(axis=1)
    if bad.any():
        stamp = int(robot['log_time'][np.argmax(bad)])
        raise BagError(f'{path}: {int(bad.sum())} odometry states are not finite (first at log '
                       f'time {stamp} ns); a damaged bag without CRCs?')
    ends.sort(key=lambda end: end[0])
    run_info = {k: v for k, v in metadata.items() if k != 'world_config'}
    boundaries = episode_numbers(ends, robot)
    cuts = np.searchsorted(boundaries, np.arange(len(ends) + 1), side='left')
    cuts = np.append(cuts, len(boundaries))
    episodes = []
    for number in range(len(ends) + 1):
        lo, hi = cuts[number], cuts[number + 1]
        complete = number < len(ends)
        if not complete and hi == lo:
            continue
        info = dict(run_info)
        if complete:
            info.update(ends[number][1])
        track = EpisodeTrack(number=len(episodes), info=info, complete=complete or not ends,
                             stamps=robot['stamp'][lo:hi], states=states[lo:hi])
        episodes.append(measure(track, config))
    learning = []
    for index, (_, values) in enumerate(ends):
        number = _number(values.get('episode'))
        learning.append({'episode': index if number is None else int(number),
                         'return': _number(values.get('return')),
                         'steps': _number(values.get('steps')),
                         'success': is_true(values.get('success'))})
    return RunAnalysis(path, metadata, config, message_count, counts, episodes, learning,
                       warnings, damage, lost)
