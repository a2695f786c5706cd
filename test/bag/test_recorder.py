"""recorder_node and player_node over real DDS: no loss, finished files, recovery, replay."""

from __future__ import annotations

from collections import Counter
import itertools
from pathlib import Path
import re
import shutil
import signal

from bag_oracles import decoded_counts
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
import numpy as np
from pulltoy_ros.bag import cdr_columns
from pulltoy_ros.bag.analysis import analyze_bag
from pulltoy_ros.bag.errors import BagError
from pulltoy_ros.bag.qos import RECORDING_DEPTH
from pulltoy_ros.bag.reader import BagReader
from pulltoy_ros.bag.recover import recover
from pulltoy_ros.bag.topics import GRAPH_TOPICS, LATCHED_TOPICS
from pulltoy_ros.core.world import WorldConfig
from pulltoy_ros.msgs import cdr
from pulltoy_ros.nodes.base import EPISODE_QOS
from pulltoy_ros.nodes.recorder_node import message_class
from pulltoy_ros.tools.bringup import GraphOptions, write_params_file
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64
from std_srvs.srv import SetBool

pytestmark = pytest.mark.ros
TALKER = str(Path(__file__).with_name('talker.py'))
DEEP = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def published(log: str) -> Counter:
    return Counter({'/' + topic.lstrip('/'): int(count)
                    for topic, count in re.findall(r'published (\S+) (\d+)', log)})


def recorded(path) -> Counter:
    with BagReader(path) as reader:
        return Counter({t: i.count for t, i in reader.topics.items() if i.count})


def start_talker(graph, steps: int, rate: float):
    return graph.start('python', name='talker', args=[TALKER, str(steps), str(rate)])


def wait_for_log(graph, process, text: str, timeout: float = 60.0) -> None:
    graph.spin_until(lambda: text in process.log() or not process.running(), timeout,
                     f'{text!r} in the log of {process.name}')
    assert text in process.log(), process.log()


@pytest.mark.parametrize('stop_signal', [signal.SIGINT, signal.SIGTERM])
def test_stop_signal_gives_a_finished_bag_with_every_published_message(
        ros_graph, tmp_path, stop_signal):
    bag = tmp_path / 'run.mcap'
    recorder = ros_graph.start('recorder_node', params={'output': str(bag)})
    # Fewer messages a topic than the recorder's queue (RECORDING_DEPTH) holds: a recorder
    # starved of CPU may fall behind a burst, but what it has not written yet waits in the
    # queue for the stop's drain (1500 of them, even at 400 a second, lost some under load).
    talker = start_talker(ros_graph, RECORDING_DEPTH - 100, 0.0)
    wait_for_log(ros_graph, talker, 'done')
    recorder.interrupt(stop_signal)
    assert recorder.popen.wait(15) == 0, recorder.log()
    counts = published(talker.log())
    assert recorded(bag) == counts
    assert decoded_counts(bag) == counts


def test_a_burst_of_stop_signals_while_recording_still_finishes_the_bag(ros_graph, tmp_path):
    # Ctrl-C pressed again, or the bring-up's stop (each child gets SIGINT twice): a handler
    # that ran inside the one before it hung the recorder with its bag unwritten.
    bag = tmp_path / 'run.mcap'
    recorder = ros_graph.start('recorder_node', params={'output': str(bag),
                                                        'flush_period': 0.05})
    talker = start_talker(ros_graph, 10000, 2000.0)
    ros_graph.spin_until(lambda: bag.exists() and bag.stat().st_size > 0
                         or not talker.running(), 30.0, 'the first chunk of the bag')
    assert talker.running(), talker.log()  # still publishing: the recorder is busy
    for number in itertools.islice(itertools.cycle([signal.SIGTERM, signal.SIGINT]), 2000):
        recorder.interrupt(number)
    assert recorder.popen.wait(15) == 0, recorder.log()
    assert decoded_counts(bag)['/robot/odom'] > 0


def test_sigkill_then_recover_keeps_every_message_up_to_the_last_flush(ros_graph, tmp_path):
    bag = tmp_path / 'killed.mcap'
    recorder = ros_graph.start('recorder_node', params={'output': str(bag),
                                                        'flush_period': 0.2})
    talker = start_talker(ros_graph, 1000, 400.0)
    wait_for_log(ros_graph, talker, 'done')
    counts = published(talker.log())
    probe = tmp_path / 'probe.mcap'

    def flushed_everything() -> bool:
        # What a kill would leave right now: copy, recover the copy, count.
        shutil.copy(bag, probe)
        try:
            result = recover(probe, tmp_path / 'probe_fixed.mcap')
            return result.message_count == sum(counts.values())
        finally:
            (tmp_path / 'probe_fixed.mcap').unlink(missing_ok=True)

    ros_graph.spin_until(flushed_everything, 10.0, 'the recorder to flush its last chunk')
    recorder.interrupt(signal.SIGKILL)
    recorder.popen.wait(5)
    with pytest.raises(BagError, match='truncated MCAP'):
        BagReader(bag).open()
    result = recover(bag)
    assert recorded(result.path) == counts
    assert decoded_counts(result.path) == counts


def test_lockstep_graph_run_is_recorded_without_loss(ros_graph, tmp_path):
    bag = tmp_path / 'graph.mcap'
    recorder = ros_graph.start('recorder_node', params={'output': str(bag)})
    episodes = ros_graph.collect('learner/episode', DiagnosticStatus, qos=EPISODE_QOS,
                                 publishers=0)
    params = write_params_file(GraphOptions(task='ball', episodes=6, mode='pulltoy', seed=3,
                                            overrides={'sim_node': {'lockstep_subscribers': 2}}),
                               tmp_path / 'params.yaml')
    ros_graph.start('pulltoy_node', params_file=params)
    learner = ros_graph.start('learner_node', params_file=params)
    # Probes of what the learner and pulltoy_node publish, matched before the first step.
    probes = {topic: ros_graph.collect(topic, message_class(GRAPH_TOPICS[topic]), qos=DEEP,
                                       raw=True)
              for topic in ('learner/reward', 'pulltoy/angle', 'cmd_vel')}
    # The sim starts stepping once robot/odom has any subscriber: it comes last.
    ros_graph.wait_for_subscribers('robot/odom', count=2)
    ros_graph.start('sim_node', params_file=params, wait=False)
    episodes.wait_for(6, timeout=60.0)  # no kick: a stalled start fails here
    steps = sum(int(v.value) for e in episodes.messages for v in e.values if v.key == 'steps')
    ros_graph.spin_until(lambda: len(probes['cmd_vel']) >= steps, 10.0,
                         f'the last command ({steps} steps)')
    recorder.interrupt(signal.SIGINT)
    assert recorder.popen.wait(15) == 0, recorder.log()
    counts = recorded(bag)
    assert counts['/learner/episode'] == 6
    for topic, probe in probes.items():
        assert counts['/' + topic] == len(probe), topic
    # One command a step, and one more for each angle the learner sent again after 2 s
    # without a new state (one clean-clone run recorded 226 commands in 225 steps).
    resent = learner.log(100_000).count('sending the last angle')
    logs = '\n'.join(f'--- {process.name}:\n{process.log()}' for process in ros_graph.processes)
    assert counts['/cmd_vel'] == steps + resent, logs
    # One state per step and one per episode start. The sim sends a state again when a new
    # odometry subscriber appears or nobody answered it (docs/graph.md), so the states are
    # counted by stamp; every copy sent is recorded on all three topics.
    assert counts['/robot/odom'] == counts['/ball/odom'] == counts['/clock']
    with BagReader(bag) as reader:
        stamps = {cdr.odometry_stamp(data) for _, _, _, data in reader.messages(['/robot/odom'])}
    assert len(stamps) == steps + 6, logs
    # Every recorded type (MarkerArray included) decodes with both independent readers.
    assert decoded_counts(bag) == counts


LOCKSTEP_PEERS = ('sim_node', 'learner_node', 'recorder_node')
START_EPISODES = 2
PERIOD = round(WorldConfig().control_period * 1e9)


def start_params(tmp_path) -> Path:
    """Params of a short lockstep run (Pulltoy baseline) whose sim waits for two readers."""
    return write_params_file(
        GraphOptions(task='ball', episodes=START_EPISODES, mode='pulltoy', seed=3,
                     overrides={'sim_node': {'lockstep_subscribers': 2}}),
        tmp_path / 'params.yaml')


def recorded_start(graph, episodes, recorder, bag) -> tuple[list[int], int]:
    """Wait for the run's episodes, stop the recorder; return its state stamps and the last."""
    episodes.wait_for(START_EPISODES, timeout=30.0)  # no kick: a stalled start fails here
    steps = sum(int(v.value) for e in episodes.messages for v in e.values if v.key == 'steps')
    recorder.interrupt(signal.SIGINT)
    assert recorder.popen.wait(15) == 0, recorder.log()
    # The logs say when the sim sent which state to how many readers, and what the
    # recorder subscribed to.
    assert '/robot/odom' in recorded(bag), '\n'.join(
        f'--- {process.name}:\n{process.log()}' for process in graph.processes)
    with BagReader(bag) as reader:
        stamps = sorted({cdr.odometry_stamp(data)
                         for _, _, _, data in reader.messages(['/robot/odom'])})
    # One state per step and per episode start.
    return stamps, (steps + START_EPISODES - 1) * PERIOD


@pytest.mark.parametrize('order', list(itertools.permutations(LOCKSTEP_PEERS)),
                         ids='-'.join)
def test_lockstep_graph_with_a_recorder_starts_whatever_order_its_peers_start_in(
        ros_graph, tmp_path, order):
    # No probe on the odometry, no kick: the sim, the learner (with pulltoy_node) and the
    # recorder must find each other by themselves, in whichever order they come up.
    bag = tmp_path / 'start.mcap'
    params = start_params(tmp_path)
    episodes = ros_graph.collect('learner/episode', DiagnosticStatus, qos=EPISODE_QOS,
                                 publishers=0)
    processes = {}
    for name in order:
        if name == 'recorder_node':
            processes[name] = ros_graph.start(name, params={'output': str(bag)})
            continue
        if name == 'learner_node':
            ros_graph.start('pulltoy_node', params_file=params)
        processes[name] = ros_graph.start(name, params_file=params)
    stamps, last = recorded_start(ros_graph, episodes, processes['recorder_node'], bag)
    # None missing from the first one recorded to the last. The very first may be missing:
    # a recorder whose reader matches the sim's writer only after the sim matched it (and
    # sent) misses what came before, if the learner answered it at once (1 run of the 6
    # orders in one of two suite runs here; docs/bags.md).
    assert stamps == list(range(stamps[0], last + PERIOD, PERIOD)), (stamps[:3], last)


def test_a_reader_that_joins_after_a_short_run_still_gets_its_episodes(ros_graph, tmp_path):
    # A learner run can end before a late reader's discovery: its episodes are kept.
    params = write_params_file(
        GraphOptions(task='ball', episodes=START_EPISODES, mode='pulltoy', seed=3),
        tmp_path / 'params.yaml')
    for name in ('pulltoy_node', 'sim_node'):
        ros_graph.start(name, params_file=params)
    learner = ros_graph.start('learner_node', params_file=params)
    wait_for_log(ros_graph, learner, f'{START_EPISODES} episodes done; idle')
    episodes = ros_graph.collect('learner/episode', DiagnosticStatus, qos=EPISODE_QOS)
    episodes.wait_for(START_EPISODES, timeout=10.0)
    numbers = [int(v.value) for e in episodes.messages for v in e.values if v.key == 'episode']
    assert numbers == list(range(numbers[0], numbers[0] + START_EPISODES)), numbers


def test_lockstep_start_reaches_a_learner_that_missed_the_first_state(ros_graph, tmp_path):
    # The race of a late reader, made certain: the sim sends its first state to the
    # recorder and a stand-in odometry reader, and the learner joins, paused, as that reader
    # leaves, so the sim sees no new subscriber. Only a state sent again reaches it.
    bag = tmp_path / 'late.mcap'
    params = start_params(tmp_path)
    recorder = ros_graph.start('recorder_node', params={'output': str(bag)})
    ros_graph.start('pulltoy_node', params_file=params)
    ros_graph.start('sim_node', params_file=params)
    stand_in = [ros_graph.collect(topic, Odometry, qos=DEEP)
                for topic in ('robot/odom', 'ball/odom')]
    for collector in stand_in:
        collector.wait_for(1)  # the first state went out, to the stand-in and the recorder
    assert ros_graph.call(SetBool, 'pause', SetBool.Request(data=True)).success
    for collector in stand_in:
        ros_graph.node.destroy_subscription(collector.subscription)
    episodes = ros_graph.collect('learner/episode', DiagnosticStatus, qos=EPISODE_QOS,
                                 publishers=0)
    learner = ros_graph.start('learner_node', params_file=params)
    # It says (WAIT_PERIOD s on) that it waits, with the sim's odometry matched.
    wait_for_log(ros_graph, learner, 'waiting for the next robot/odom and ball/odom '
                 '(1 robot/odom publisher(s))')
    assert ros_graph.call(SetBool, 'pause', SetBool.Request(data=False)).success
    stamps, last = recorded_start(ros_graph, episodes, recorder, bag)
    # The learner acted on the first state: the run has every state from stamp 0 on.
    assert stamps == list(range(0, last + PERIOD, PERIOD)), (stamps[:3], last)
    # The recording splits into the learner's episodes (the last summary may have reached
    # the recorder after it was stopped); each one's start state and steps, in its own.
    summaries = [{v.key: int(v.value) for v in e.values if v.key in ('steps', 'stamp_ns')}
                 for e in episodes.messages]
    complete = [e for e in analyze_bag(bag).episodes if e.complete]
    assert complete, 'no learner/episode in the recording'
    assert [(len(e.states) - 1, e.stamps[-1]) for e in complete] == [
        (s['steps'], s['stamp_ns']) for s in summaries[:len(complete)]]


def test_replay_reproduces_the_topics_and_counts_of_a_bag(ros_graph, chase_bag):
    path, _ = chase_bag
    with BagReader(path) as reader:
        expected = {t: i.count for t, i in reader.topics.items()}
    probes = {topic: ros_graph.collect(topic, message_class(GRAPH_TOPICS[topic.lstrip('/')]
                                                            if topic != '/clock' else
                                                            GRAPH_TOPICS['/clock']),
                                       qos=LATCHED if topic.lstrip('/') in LATCHED_TOPICS
                                       else DEEP, publishers=0, raw=True)
              for topic in expected}
    player = ros_graph.start('player_node', params={
        'bag': str(path), 'rate': 20.0, 'clock': True, 'wait_subscribers': 1}, wait=False)
    ros_graph.spin_until(lambda: all(len(probes[t]) >= n for t, n in expected.items()), 30.0,
                         'every replayed message')
    assert player.popen.wait(15) == 0, player.log()
    assert {t: len(p) for t, p in probes.items()} == expected


@pytest.mark.parametrize('clock', [False, True])
def test_replay_of_a_namespaced_bag_plays_its_clock_only_when_asked(ros_graph, team1_bag,
                                                                    clock):
    bag = team1_bag
    with BagReader(bag) as reader:
        states = reader.topics['/team1/robot/odom'].count
    robot = ros_graph.collect('/team1/robot/odom', Odometry, qos=DEEP, publishers=0)
    clocks = {topic: ros_graph.collect(topic, Clock, qos=DEEP, publishers=0)
              for topic in ('/team1/clock', '/clock')}
    player = ros_graph.start('player_node', params={
        'bag': str(bag), 'rate': 20.0, 'clock': clock, 'topics': ['robot/odom', 'clock'],
        'wait_subscribers': 1}, wait=False)
    robot.wait_for(states, timeout=30.0)
    assert player.popen.wait(15) == 0, player.log()
    ros_graph.spin_for(0.2)  # anything still in flight
    # The recorded <ns>/clock is the bag's clock: played with clock:=true, and no /clock
    # is made up beside it.
    assert {topic: len(c) for topic, c in clocks.items()} == {
        '/team1/clock': states if clock else 0, '/clock': 0}


def test_replayed_angles_drive_a_live_pulltoy_node_to_the_recorded_commands(
        ros_graph, chase_bag):
    path, _ = chase_bag
    with BagReader(path) as reader:
        recorded_twists = [cdr_columns.twist(batch) for batch in reader.batches(['/cmd_vel'])]
    expected = {k: np.concatenate([t[k] for t in recorded_twists]) for k in ('vx', 'wz')}
    # The chase of conftest drives the Pulltoy law at V_c = max_wheel_speed, A = 1.
    ros_graph.start('pulltoy_node', params={'speed': WorldConfig().max_wheel_speed,
                                            'gain': 1.0})
    twists = ros_graph.collect('cmd_vel', Twist, qos=DEEP)
    ros_graph.sync_with('pulltoy_node')  # its cmd_vel writer knows the probe's reader
    # At the recorded pace (40 Hz, 2.7 s): pulltoy_node reads with depth 10 (STREAM_QOS),
    # so it may fall 250 ms behind. At 20x (800 angles/s) 12 ms were enough to lose
    # angles, and under load it did (a node stopped for 0.2 s in a 20x burst got 14 of 106).
    player = ros_graph.start('player_node', params={
        'bag': str(path), 'rate': 1.0, 'topics': ['pulltoy/angle'], 'wait_subscribers': 1},
        wait=False)
    twists.wait_for(len(expected['vx']), timeout=30.0)
    assert player.popen.wait(15) == 0, player.log()
    np.testing.assert_allclose([t.linear.x for t in twists.messages], expected['vx'], atol=1e-9)
    np.testing.assert_allclose([t.angular.z for t in twists.messages], expected['wz'], atol=1e-9)


def test_a_play_stopped_by_ctrl_c_ends_at_once_with_exit_0(ros_graph, chase_bag):
    path, _ = chase_bag
    angles = ros_graph.collect('pulltoy/angle', Float64, qos=DEEP, publishers=0)
    player = ros_graph.start('player_node', params={
        'bag': str(path), 'rate': 0.1, 'topics': ['pulltoy/angle'], 'wait_subscribers': 1},
        wait=False)
    angles.wait_for(3, timeout=30.0)  # playing: 27 s of it left at this rate
    player.interrupt(signal.SIGINT)
    assert player.popen.wait(10) == 0, player.log()
    assert 'Traceback' not in player.log() and 'stopped after' in player.log(), player.log()


def test_a_subscriber_stalled_mid_play_is_named_by_the_player(ros_graph, chase_bag):
    path, _ = chase_bag
    pulltoy = ros_graph.start('pulltoy_node')
    twists = ros_graph.collect('cmd_vel', Twist, qos=DEEP)
    ros_graph.sync_with('pulltoy_node')
    player = ros_graph.start('player_node', params={
        'bag': str(path), 'rate': 0.5, 'topics': ['pulltoy/angle'], 'wait_subscribers': 1},
        wait=False)
    twists.wait_for(5, timeout=30.0)  # the play is on, and reaches pulltoy_node
    pulltoy.interrupt(signal.SIGSTOP)  # its reader stops acknowledging, still matched
    try:
        assert player.popen.wait(30) == 0, player.log()
    finally:
        pulltoy.interrupt(signal.SIGCONT)
    assert 'not acknowledged within 5 s: /pulltoy/angle (1 matched subscription(s))' in \
        player.log(), player.log()
