"""
The whole graph over DDS.

Lockstep determinism, two namespaced graphs in one domain, learning, resuming from the
table.
"""

from __future__ import annotations

from pathlib import Path

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
import numpy as np
from pulltoy_ros.bag.topics import absolute, GRAPH_TOPICS
from pulltoy_ros.core.agent import Agent
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.msgs.convert import time_ns
from pulltoy_ros.testing import START_TIMEOUT
from pulltoy_ros.testing.reference import lockstep_reference
from pulltoy_ros.tools.bringup import CLOCK_REMAP, COMPOSED_MODULE, episode_record, GraphOptions
from pulltoy_ros.tools.bringup import NODES, write_params_file
from pulltoy_ros.tools.node_graph import stop_processes
import pytest
import rclpy
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64
from std_srvs.srv import SetBool

pytestmark = pytest.mark.ros

DEEP = 100_000  # reader history: the probe must not drop anything at full lockstep speed


def start_graph(graph, params: Path, composed: bool = False, *collectors,
                namespace: str = '', resume: bool = True) -> None:
    """Start the graph paused, let the probe's ``collectors`` match, then run it."""
    if composed:
        graph.start(COMPOSED_MODULE, params_file=params, remaps=CLOCK_REMAP, wait=False,
                    namespace=namespace)
    else:
        for name in NODES:
            graph.start(name, params_file=params, remaps=CLOCK_REMAP, wait=False,
                        namespace=namespace)
    for collector in collectors:
        graph.spin_until(lambda: collector.subscription.get_publisher_count() > 0, START_TIMEOUT,
                         f'a publisher on {collector.topic}')
    for name in NODES:
        graph.sync_with(absolute(name, namespace or '/'))
    if resume:
        resume_graph(graph, namespace)


def resume_graph(graph, namespace: str = '') -> None:
    """Let a graph started paused run: ``pause(false)`` to its sim."""
    request = SetBool.Request(data=False)
    assert graph.call(SetBool, absolute('pause', namespace or '/'), request).success


class LockstepRun:
    """
    A lockstep graph started paused (in ``namespace``) with the probe's collectors on it.

    :meth:`resume` lets it run; :meth:`results` waits for ``options.episodes`` episodes
    and returns every pose, angle, episode and ``clock`` stamp of the graph.
    """

    def __init__(self, graph, tmp_path: Path, options: GraphOptions, composed: bool = False,
                 namespace: str = ''):
        self.graph = graph
        self.options = options
        self.namespace = namespace
        options.overrides.setdefault('sim_node', {})['start_paused'] = True
        params = write_params_file(
            options, tmp_path / f'params_{composed}{namespace.replace("/", "_")}.yaml')
        # A start state that nobody answered in time goes again (docs/graph.md): one state.
        self.robot = graph.collect(self.name('robot/odom'), Odometry, qos=DEEP, publishers=0,
                                   skip_repeats=True)
        # A learner that heard no state for WAIT_PERIOD s sends its angle again: one angle.
        self.angles = graph.collect(self.name('pulltoy/angle'), Float64, qos=DEEP,
                                    publishers=0, skip_repeats=True)
        self.episodes = graph.collect(self.name('learner/episode'), DiagnosticStatus,
                                      qos=DEEP, publishers=0)
        self.clock = graph.collect(self.name('clock'), Clock, qos=DEEP, publishers=0,
                                   skip_repeats=True)
        start_graph(graph, params, composed, self.robot, self.angles, self.episodes,
                    self.clock, namespace=namespace, resume=False)

    def name(self, topic: str) -> str:
        return absolute(topic, self.namespace or '/')

    def resume(self) -> None:
        resume_graph(self.graph, self.namespace)

    def results(self):
        self.episodes.wait_for(self.options.episodes, timeout=60.0)
        states = sum(episode_record(m)['steps'] + 1 for m in self.episodes.messages)
        self.graph.spin_until(lambda: len(self.robot) >= states and len(self.clock) >= states,
                              10.0, f'the last odometry and clock of {self.name("")}')
        poses = [(m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.orientation.z,
                  time_ns(m.header.stamp)) for m in self.robot.messages]
        records = [episode_record(m) for m in self.episodes.messages]
        clock = [time_ns(m.clock) for m in self.clock.messages]
        return poses, [m.data for m in self.angles.messages], records, clock


def run_lockstep(graph, tmp_path: Path, options: GraphOptions, composed: bool = False):
    """Start the graph, record poses, angles, episodes and clock until options.episodes."""
    run = LockstepRun(graph, tmp_path, options, composed)
    run.resume()
    return run.results()


def assert_equals_reference(results, reference) -> None:
    """Check a live run against its in-process replay: every pose, angle, episode, stamp."""
    poses, angles, episodes, clock = results
    assert len(poses) == len(reference.poses)
    for step, (got, want) in enumerate(zip(poses, reference.poses)):
        assert got == want, f'robot/odom differs at step {step}: {got} != {want}'
    assert all(a != b for a, b in zip(reference.angles, reference.angles[1:])), \
        'the angle collector drops a repeat: a reference with one would not compare'
    assert angles == reference.angles
    assert [(e['episode'], e['steps'], e['success']) for e in episodes] == [
        (e.episode, e.steps, e.success) for e in reference.episodes]
    assert clock == [pose[3] for pose in reference.poses]  # sim time of every state


def test_lockstep_graph_equals_the_in_process_core_and_composed_run(ros_graph, tmp_path):
    options = GraphOptions(task='ball', episodes=3, seed=4)
    results = run_lockstep(ros_graph, tmp_path, options)
    assert_equals_reference(results, lockstep_reference(LearnerArgs(task='ball', seed=5), 3,
                                                        sim_seed=4))
    for process in list(ros_graph.processes):
        ros_graph.stop(process)
    again = run_lockstep(ros_graph, tmp_path, options, composed=True)
    assert again == results


def sim_time_follower(graph, namespace: str):
    """Return a node of ``namespace`` on sim time, with the graph's remapping of /clock."""
    node = rclpy.create_node('clock_follower', namespace=namespace, context=graph.context,
                             cli_args=['--ros-args', '-r', f'/clock:={CLOCK_REMAP["/clock"]}'],
                             parameter_overrides=[Parameter('use_sim_time', value=True)])
    graph.executor.add_node(node)
    return node


def endpoints(graph, topic: str) -> set[tuple[str, str]]:
    """(namespace, name) of every node publishing or subscribing ``topic``."""
    infos = (graph.node.get_publishers_info_by_topic(topic)
             + graph.node.get_subscriptions_info_by_topic(topic))
    return {(info.node_namespace, info.node_name) for info in infos}


def test_two_namespaced_lockstep_graphs_share_a_domain_each_on_its_own(ros_graph, tmp_path):
    teams = {'/team1': (GraphOptions(task='ball', episodes=3, seed=4),
                        lockstep_reference(LearnerArgs(task='ball', seed=5), 3, sim_seed=4)),
             '/team2': (GraphOptions(task='defense', episodes=3, seed=7),
                        lockstep_reference(LearnerArgs(task='defense', seed=8), 3, sim_seed=7))}
    followers = {ns: sim_time_follower(ros_graph, ns) for ns in teams}
    try:
        runs = {ns: LockstepRun(ros_graph, tmp_path, options, namespace=ns)
                for ns, (options, _) in teams.items()}
        for run in runs.values():
            run.resume()
        results = {ns: run.results() for ns, run in runs.items()}
        for ns, (_, reference) in teams.items():
            assert_equals_reference(results[ns], reference)
        # Each graph only among itself (and the probe): no endpoint of the other, nothing
        # left on a root name, /clock included.
        probe = (ros_graph.node.get_namespace(), ros_graph.node.get_name())
        for ns in teams:
            own = {(ns, name) for name in (*NODES, 'clock_follower')} | {probe}
            for topic in [*GRAPH_TOPICS, 'clock']:
                assert endpoints(ros_graph, absolute(topic, ns)) <= own, (ns, topic)
        for topic in [*GRAPH_TOPICS, 'clock']:
            assert ros_graph.node.count_publishers(absolute(topic, '/')) == 0, topic
        # A node on sim time follows its own graph's clock, up to its last state.
        last = {ns: results[ns][0][-1][3] for ns in teams}
        assert last['/team1'] != last['/team2']
        for ns, follower in followers.items():
            ros_graph.spin_until(lambda: follower.get_clock().now().nanoseconds == last[ns],
                                 10.0, f'{ns}/clock_follower at {last[ns]} ns')
            assert (ns, 'clock_follower') in endpoints(ros_graph, absolute('clock', ns))
    finally:
        for follower in followers.values():
            ros_graph.executor.remove_node(follower)
            follower.destroy_node()


def test_learner_learns_ball_and_resumes_from_its_table(ros_graph, tmp_path):
    table = tmp_path / 'ball.npz'
    trained = 20
    options = GraphOptions(task='ball', episodes=trained, table=str(table),
                           overrides={'learner_node': {'init': 'zero', 'save_every': 10},
                                      'sim_node': {'start_paused': True}})
    params = write_params_file(options, tmp_path / 'params.yaml')
    episodes = ros_graph.collect('learner/episode', DiagnosticStatus, qos=DEEP, publishers=0)
    start_graph(ros_graph, params, False, episodes)
    episodes.wait_for(trained, timeout=90.0)
    learner = ros_graph.processes[-1]
    ros_graph.stop(learner)  # saves on shutdown
    # What was learned is what the core learns on the same run, to the bit: every update
    # of the node (state conversion, the Q update, the table file) counts. (A greedy
    # success above the zero table's is no test on vss: 0.94 vs 0.97 after 60 episodes.)
    args = LearnerArgs(task='ball', init='zero', seed=1)
    reference = lockstep_reference(args, trained)
    assert np.count_nonzero(reference.agent.table), 'the reference learned nothing'
    saved = Agent.load(table, args)
    assert saved.episodes == trained
    np.testing.assert_array_equal(saved.table, reference.agent.table)
    assert [(r['episode'], r['steps'], r['success'])
            for r in map(episode_record, episodes.messages)] == [
        (e.episode, e.steps, e.success) for e in reference.episodes]

    episodes.clear()
    more = GraphOptions(**{**options.__dict__, 'episodes': 3})
    # Paused until the new learner's episode writer knows the probe (volatile QoS): else
    # its first episodes can be over before discovery.
    assert ros_graph.call(SetBool, 'pause', SetBool.Request(data=True)).success
    ros_graph.start('learner_node', params_file=write_params_file(more, tmp_path / 'more.yaml'))
    ros_graph.spin_until(lambda: episodes.subscription.get_publisher_count() > 0, START_TIMEOUT,
                         'the new learner on learner/episode')
    ros_graph.sync_with('learner_node')
    assert ros_graph.call(SetBool, 'pause', SetBool.Request(data=False)).success
    records = [episode_record(m) for m in episodes.wait_for(3, timeout=30.0)]
    assert [r['episode'] for r in records] == [trained, trained + 1, trained + 2]
    ros_graph.stop(ros_graph.processes[-1])
    assert Agent.load(table, args).episodes == trained + 3


@pytest.mark.parametrize('composed', [False, True], ids=['three_processes', 'composed'])
def test_a_running_graph_stopped_by_ctrl_c_exits_0_and_logs_no_error(
        ros_graph, tmp_path, composed):
    options = GraphOptions(task='ball', overrides={'sim_node': {'start_paused': True}})
    params = write_params_file(options, tmp_path / 'params.yaml')
    episodes = ros_graph.collect('learner/episode', DiagnosticStatus, qos=DEEP, publishers=0)
    start_graph(ros_graph, params, composed, episodes)
    episodes.wait_for(3, timeout=60.0)  # stepping at full speed: a callback is in flight
    processes = list(ros_graph.processes)
    # A terminal's Ctrl-C reaches every process of its group at once; the second SIGINT of
    # the harness (stop after interrupt) is a second Ctrl-C.
    assert not stop_processes(processes), 'a node had to be killed'
    for process in processes:
        log = process.log(tail=10 ** 7)
        assert process.returncode == 0, f'{process.name} exit {process.returncode}:\n{log}'
        for sign in ('FATAL', 'ERROR', 'Traceback', 'Exception'):
            assert sign not in log, f'{process.name} logged {sign!r} at its stop:\n{log}'
