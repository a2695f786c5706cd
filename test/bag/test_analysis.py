"""``pulltoy analyze`` gives the in-process experiments' numbers from their bags."""

from __future__ import annotations

from collections import Counter
import json

import numpy as np
from pulltoy_ros.bag import topics
from pulltoy_ros.bag.analysis import analyze_bag
from pulltoy_ros.bag.reader import BagReader
from pulltoy_ros.bag.report import write_report
from pulltoy_ros.bag.trajectory import Episode, episode_status, write_trajectory
from pulltoy_ros.bag.writer import BagWriter
from pulltoy_ros.core.world import BALL_X, Scenario, STATE_SIZE, World, WorldConfig
from pulltoy_ros.msgs.convert import state_to_odometry
from pulltoy_ros.tools import controller_runs, experiments
from pulltoy_ros.tools.cli import main as cli
from pulltoy_ros.tools.controller_runs import Law
from pulltoy_ros.tools.experiment_bags import write_compare_bag, write_moving_ball_bag
import pytest
from rclpy.serialization import serialize_message


def test_episodes_time_to_catch_and_learning_curve_match_the_run(chase_bag):
    path, episodes = chase_bag
    run = analyze_bag(path)
    period = WorldConfig().control_period
    assert [e.steps for e in run.episodes] == [len(e.states) - 1 for e in episodes]
    for track, episode in zip(run.episodes, episodes):
        np.testing.assert_allclose(track.states, episode.states, atol=1e-12)
        if episode.info['success']:
            assert track.time_to_catch == pytest.approx((len(episode.states) - 1) * period,
                                                        abs=1e-9)
        assert track.success == episode.info['success']
        assert track.episode_return == pytest.approx(episode.rewards.sum())
        assert track.info['task'] == 'ball' and track.info['controller'] == 'pulltoy'
    assert [row['episode'] for row in run.learning] == [0, 1, 2, 3]
    assert not run.warnings


def test_a_namespaced_bag_is_analyzed_by_its_relative_topic_names(chase_bag, team1_bag):
    plain, namespaced = analyze_bag(chase_bag[0]), analyze_bag(team1_bag)
    assert all(topic.startswith('/team1/') for topic in namespaced.topic_counts)
    assert len(namespaced.episodes) == len(plain.episodes) == 4
    for got, want in zip(namespaced.episodes, plain.episodes):
        np.testing.assert_array_equal(got.states, want.states)
        assert (got.success, got.time_to_catch) == (want.success, want.time_to_catch)
    assert namespaced.learning == plain.learning and not namespaced.warnings


def test_a_state_sent_again_is_one_state(chase_bag, tmp_path):
    # sim_node sends an unanswered start state again (docs/graph.md): a recorder keeps both.
    path = chase_bag[0]
    copy = tmp_path / 'resent.mcap'
    with BagReader(path) as reader, BagWriter(copy, metadata=reader.metadata.get('pulltoy')) \
            as writer:
        channels = {name: writer.add_topic(name, info.type_name, info.profiles)
                    for name, info in reader.topics.items()}
        sent = Counter()
        for topic, log_time, publish_time, data in reader.messages():
            copies = 3 if topic.endswith('/odom') and sent[topic] in (0, 40) else 1
            for number in range(copies):
                writer.write(channels[topic], data, log_time + number, publish_time + number)
            sent[topic] += 1
    plain, resent = analyze_bag(path), analyze_bag(copy)
    assert resent.topic_counts['/robot/odom'] == plain.topic_counts['/robot/odom'] + 4
    assert [e.summary() for e in resent.episodes] == [e.summary() for e in plain.episodes]
    assert not resent.warnings


def test_a_still_episode_counts_its_steps(tmp_path):
    config = WorldConfig()
    world = World(config)
    world.reset(np.random.default_rng(3), Scenario.RANDOM)
    path = write_trajectory(tmp_path / 'one.mcap', [Episode(np.repeat(world.state.T, 5, 0))])
    run = analyze_bag(path)
    assert len(run.episodes) == 1 and run.episodes[0].complete
    assert run.episodes[0].steps == 4


def moving_ball_bag(tmp_path):
    """Run the Fig 1.1(b) experiment in-process and write its trajectories as one bag."""
    return write_moving_ball_bag(tmp_path / 'fig1_1b.mcap'), experiments.moving_ball()


def test_moving_ball_bag_gives_the_in_process_catch_times(tmp_path):
    path, reference = moving_ball_bag(tmp_path)
    run = analyze_bag(path)
    times = {e.info['controller']: e.time_to_catch for e in run.episodes}
    assert times['pulltoy'] == pytest.approx(reference['pulltoy']['catch_s'], abs=1e-9)
    assert times['thruster'] == pytest.approx(reference['thruster']['catch_s'], abs=1e-9)


def fig1_2_bag(tmp_path, angles, distances):
    return write_compare_bag(tmp_path / 'fig1_2.mcap', angles, distances, 3.0)


def test_fig1_2_time_differences_match_the_in_process_grid(tmp_path):
    angles, distances = (0.0, 90.0, 180.0), (0.3, 0.6)
    path = fig1_2_bag(tmp_path, angles, distances)
    config = WorldConfig()
    pulltoy = controller_runs.grid_times(config, Law.PULLTOY, [controller_runs.PULLTOY_GAIN],
                                         angles, distances, 3.0)[0]
    thruster = controller_runs.grid_times(config, Law.THRUSTER, [controller_runs.THRUSTER_GAIN],
                                          angles, distances, 3.0)[0]
    out = tmp_path / 'report'
    write_report([analyze_bag(path)], [], out, [path])
    figure = json.loads((out / 'report.json').read_text())['figures']['fig1_2']
    assert figure['angles_deg'] == list(angles) and figure['distances_m'] == list(distances)
    np.testing.assert_allclose(np.array(figure['time_difference_s'], dtype=float),
                               np.squeeze(thruster - pulltoy), atol=1e-6)
    assert (out / 'fig1_2.png').stat().st_size > 0


def test_analyze_cli_writes_markdown_json_and_every_paper_figure(tmp_path, chase_bag):
    fig1_1b, _ = moving_ball_bag(tmp_path)
    fig1_2 = fig1_2_bag(tmp_path, (0.0, 180.0), (0.4,))
    out = tmp_path / 'report'
    assert cli(['analyze', str(fig1_1b), str(fig1_2), str(chase_bag[0]), '--out', str(out)]) == 0
    report = json.loads((out / 'report.json').read_text())
    assert set(report['figures']) == {'fig1_1b', 'fig1_2'}
    assert len(report['bags']) == 3 and not report['errors']
    for name in ('fig1_1b.png', 'fig1_2.png', 'report.md', 'field_02_chase.png',
                 'learning_02_chase.png'):
        assert (out / name).stat().st_size > 0
    assert 'Fig 1.1(b) from bags' in (out / 'report.md').read_text()


def test_fig1_4_and_fig1_5_come_from_labelled_learning_bags(tmp_path, make_chase):
    labelled = []
    runs = (('fig1_4', Scenario.RANDOM), ('fig1_5_offense', Scenario.RANDOM),
            ('fig1_5_defense', Scenario.DEFENSE))
    for experiment, scenario in runs:
        episodes = make_chase(3, seed=len(labelled), scenario=scenario)
        labelled.append(write_trajectory(tmp_path / f'{experiment}.mcap', episodes,
                                         metadata={'experiment': experiment,
                                                   'controller': 'qlearning'}))
    out = tmp_path / 'report'
    assert cli(['analyze', *map(str, labelled), '--out', str(out)]) == 0
    figures = json.loads((out / 'report.json').read_text())['figures']
    assert set(figures) == {'fig1_4', 'fig1_4b', 'fig1_5_offense', 'fig1_5_defense'}
    for name in ('fig1_4a.png', 'fig1_4b.png', 'fig1_5a.png', 'fig1_5b.png'):
        assert (out / name).stat().st_size > 0
    defense = figures['fig1_5_defense']['episodes']
    assert all(e['defense_angle_deg'] is not None for e in defense if e['time_to_catch'])


def test_an_episode_with_no_recorded_state_is_reported_but_not_drawn(tmp_path):
    # A recorder that matched late can hold a learner/episode with no state before it.

    path = tmp_path / 'late.mcap'
    with BagWriter(path) as writer:
        channels = {name: writer.add_topic(topics.absolute(name), topics.GRAPH_TOPICS[name])
                    for name in (topics.ROBOT_ODOM, topics.BALL_ODOM, topics.EPISODE)}
        writer.write(channels[topics.EPISODE], serialize_message(episode_status(
            {'episode': 0, 'steps': 3, 'success': False})), 1, 1)
        robot, ball = state_to_odometry(np.zeros(9) + [0, 0, 0, 0, 0, 0.3, 0, 0, 0],
                                        WorldConfig(), 2)
        writer.write(channels[topics.ROBOT_ODOM], serialize_message(robot), 2, 2)
        writer.write(channels[topics.BALL_ODOM], serialize_message(ball), 2, 2)
        writer.write(channels[topics.EPISODE], serialize_message(episode_status(
            {'episode': 1, 'steps': 0, 'success': False})), 3, 3)
    run = analyze_bag(path)
    assert [len(e.states) for e in run.episodes] == [0, 1]
    out = tmp_path / 'report'
    write_report([run], [], out, [path])
    assert '| 0 |' in (out / 'report.md').read_text()


def write_two_episodes(path, names_stamps: bool):
    """Two episodes (3 and 2 states) whose first end is logged after the second's start."""
    still = np.zeros(STATE_SIZE)
    still[BALL_X] = 0.3  # apart from the robot
    with BagWriter(path) as writer:
        channels = {name: writer.add_topic(topics.absolute(name), topics.GRAPH_TOPICS[name])
                    for name in (topics.ROBOT_ODOM, topics.BALL_ODOM, topics.EPISODE)}

        def state(stamp: int) -> None:
            robot, ball = state_to_odometry(still, WorldConfig(), stamp)
            writer.write(channels[topics.ROBOT_ODOM], serialize_message(robot), stamp, stamp)
            writer.write(channels[topics.BALL_ODOM], serialize_message(ball), stamp, stamp)

        def end(episode: int, last: int, logged: int) -> None:
            info = {'episode': episode, 'steps': 2 - episode, 'success': False}
            if names_stamps:
                info['stamp_ns'] = last
            writer.write(channels[topics.EPISODE], serialize_message(episode_status(info)),
                         logged, logged)

        for stamp in (0, 10, 20, 30):
            state(stamp)
        end(0, 20, 31)  # after the start state of episode 1 (stamp 30)
        state(40)
        end(1, 40, 41)
    return path


def test_an_episode_end_logged_after_the_next_start_still_ends_its_own_episode(tmp_path):
    # The learner publishes its summary after asking reset: the sim's next start state
    # (another writer) can reach a recorder first.
    run = analyze_bag(write_two_episodes(tmp_path / 'late_end.mcap', names_stamps=True))
    assert [len(e.states) for e in run.episodes] == [3, 2]
    assert [e.steps for e in run.episodes] == [2, 1]
    # Without the stamp (older bags) the order of arrival decides.
    run = analyze_bag(write_two_episodes(tmp_path / 'old.mcap', names_stamps=False))
    assert [len(e.states) for e in run.episodes] == [4, 1]
