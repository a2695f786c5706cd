"""The lockstep graph with recording on for 60 s: every published message is in the bag."""

from __future__ import annotations

from collections import Counter, deque
import signal
import time

from faultkit import full_log, wait_for_log
from pulltoy_ros.bag.reader import BagReader
from pulltoy_ros.bag.topics import GRAPH_TOPICS, LATCHED_TOPICS
from pulltoy_ros.nodes.base import LATCHED_QOS
from pulltoy_ros.nodes.recorder_node import message_class
from pulltoy_ros.testing import START_TIMEOUT
from pulltoy_ros.tools.bringup import episode_record, GraphOptions, NODES, subscriber_names
from pulltoy_ros.tools.bringup import write_params_file
import pytest
from std_srvs.srv import SetBool

pytestmark = [pytest.mark.ros, pytest.mark.slow,
              pytest.mark.timeout(900)]  # 60 s of running, then the bag is read
DURATION = 60.0  # s of lockstep running
DEEP = 1_000_000  # probe history: nothing may be dropped
QUIET_SPINS = 200  # probe spins (5 ms each at most) without a new message: it has them all
TOPICS = ('robot/odom', 'ball/odom', 'pulltoy/angle', 'cmd_vel', 'learner/reward',
          'learner/episode', 'goal/pose', 'own_goal/pose', '/clock', 'field/markers')


def test_lockstep_graph_recorded_for_a_minute_loses_no_message(ros_graph, tmp_path):
    bag = tmp_path / 'load.mcap'
    params = write_params_file(GraphOptions(task='ball', episodes=0, seed=5,
                                            overrides={'sim_node': {'start_paused': True}}),
                               tmp_path / 'params.yaml')
    recorder = ros_graph.start('recorder_node', params={'output': str(bag)})
    probes = {topic: ros_graph.collect(
        topic, message_class(GRAPH_TOPICS[topic]), publishers=0, raw=topic != 'learner/episode',
        qos=LATCHED_QOS if topic in LATCHED_TOPICS else DEEP) for topic in TOPICS}
    nodes = {name: ros_graph.start(name, params_file=params, wait=False) for name in NODES}
    for topic in ('robot/odom', 'pulltoy/angle', 'cmd_vel', 'learner/episode'):
        ros_graph.spin_until(lambda: probes[topic].subscription.get_publisher_count() > 0,
                             START_TIMEOUT, f'a publisher on {topic}')
    for name in NODES:
        ros_graph.sync_with(name)
    ros_graph.spin_until(lambda: 'recorder_node' in subscriber_names(ros_graph.node,
                                                                     'robot/odom'),
                         START_TIMEOUT, "the recorder's robot/odom subscription")
    assert ros_graph.call(SetBool, 'pause', SetBool.Request(data=False)).success
    started = time.monotonic()
    ros_graph.spin_for(DURATION)  # the soak itself: the probes collect all along
    learner = nodes['learner_node']
    mark = len(full_log(learner))
    assert ros_graph.call(SetBool, 'pause', SetBool.Request(data=True)).success
    elapsed = time.monotonic() - started
    # Paused, the loop holds one command, but the learner sends its last angle again every
    # WAIT_PERIOD (2 s), and pulltoy_node answers each; so does it for a first angle that
    # reached the probe before pulltoy_node had matched the learner. Loop invariants on the
    # angle count do not hold then: a probe that lagged more than 2 s behind a fast graph
    # (1,200-1,400 steps/s here) never saw them "settle". So: once the learner says that it
    # waits (it has answered the last state), stop it; then nothing more is sent, and the
    # probe has it all once its counts stand still.
    wait_for_log(ros_graph, learner, 'waiting for the sim', after=mark)
    ros_graph.stop(learner)
    counts: deque[dict[str, int]] = deque(maxlen=QUIET_SPINS + 1)

    def quiet() -> bool:  # counts only grow: equal QUIET_SPINS spins apart, none came
        counts.append({topic: len(probe) for topic, probe in probes.items()})
        return len(counts) == counts.maxlen and counts[0] == counts[-1]

    ros_graph.spin_until(quiet, 30.0, 'the probe to take the last messages')
    recorder.interrupt(signal.SIGINT)
    assert recorder.popen.wait(30) == 0, recorder.log()
    with BagReader(bag) as reader:
        recorded = Counter({t: i.count for t, i in reader.topics.items() if i.count})
    published = Counter({'/' + topic.lstrip('/'): len(probe) for topic, probe in probes.items()})
    episodes = [episode_record(m) for m in probes['learner/episode'].messages]
    steps = len(probes['cmd_vel'])
    print(f'\n{elapsed:.1f} s, {steps} steps ({steps / elapsed:.0f} steps/s), '
          f'{len(episodes)} episodes, {sum(published.values())} messages published, '
          f'{sum(recorded[t] for t in published)} recorded; per topic: '
          + ', '.join(f'{t} {published[t]}/{recorded[t]}' for t in sorted(published)))
    assert {topic: recorded[topic] for topic in published} == published
    # One reward and one clock tick per state; one command for each angle but those that
    # reached the probe before pulltoy_node had matched the learner (each sent again).
    assert (published['/robot/odom'] == published['/ball/odom'] == published['/clock']
            == published['/learner/reward'])
    resent = full_log(learner).count('sending the last angle')
    assert 0 <= published['/pulltoy/angle'] - published['/cmd_vel'] <= resent
    assert steps > 1000 and len(episodes) > 10
