"""``pulltoy graph``: a bring-up run, and a clean stop of every child on SIGTERM."""

from __future__ import annotations

import os
from pathlib import Path
import signal
import struct
import subprocess
import sys
import time

from child_output import read_until
from mcap.reader import make_reader
from pulltoy_ros.tools import cli
from pulltoy_ros.tools.bringup import GraphOptions, NODES, run_graph
import pytest
import yaml

pytestmark = pytest.mark.ros


def children_of(pid: int) -> list[int]:
    """Pids whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / 'stat').read_text().rsplit(')', 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_run_graph_reports_every_episode_of_a_lockstep_run(tmp_path):
    result = run_graph(GraphOptions(task='ball', episodes=5, isolated=True, progress=False,
                                    record=False, workdir=str(tmp_path)))
    assert [e['episode'] for e in result.episodes] == [0, 1, 2, 3, 4]
    assert result.steps == sum(e['steps'] for e in result.episodes) > 0
    assert 'episodes, success' in result.summary()


def test_a_graph_under_a_namespace_records_its_namespaced_topics(tmp_path):
    bag = tmp_path / 'team1.mcap'
    result = run_graph(GraphOptions(task='ball', episodes=3, isolated=True, progress=False,
                                    namespace='team1', bag=str(bag), workdir=str(tmp_path)))
    assert [e['episode'] for e in result.episodes] == [0, 1, 2]
    with bag.open('rb') as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        # A start state goes again, byte for byte, when a subscriber joins late or nobody
        # answered it within RESEND_PERIOD (sim_node): count each state once, by stamp (a
        # Header and a Clock both begin with the time, after the encapsulation).
        stamps = {topic: sorted({struct.unpack_from('<iI', message.data, 4) for _, _, message
                                 in reader.iter_messages(topics=[topic])})
                  for topic in ('/team1/robot/odom', '/team1/clock')}
    counts = {channel.topic: summary.statistics.channel_message_counts[channel_id]
              for channel_id, channel in summary.channels.items()}
    assert all(topic.startswith('/team1/') for topic in counts), counts
    states, clocks = stamps['/team1/robot/odom'], stamps['/team1/clock']
    assert len(states) == result.steps + len(result.episodes)  # every step's and each start
    # The sim sends /clock only to matched readers: the recorder's clock reader may match
    # after its odometry readers (the start goes out on those), so the run's first ticks
    # can be missing from the bag (2 of 3 clean-clone runs lacked the first), never a later
    # one, and none that is not a state's.
    missing = sorted(set(states) - set(clocks))
    assert clocks and clocks == states[len(states) - len(clocks):], (
        f'{len(states)} states, {len(clocks)} clocks; states without a clock: {missing[:5]}'
        f' (first state {states[0]}, last {states[-1]})')
    # The generated file keys every node's section for any namespace, each one last.
    document = yaml.safe_load((tmp_path / 'params.yaml').read_text())
    assert list(document)[-len(NODES):] == [f'/**/{name}' for name in NODES]


@pytest.mark.parametrize('namespace', ['1team', 'team-1', 'team//1'])
def test_graph_refuses_a_namespace_that_ros_refuses(namespace, capsys):
    assert cli.main(['graph', '--namespace', namespace]) == 2
    assert f'namespace {namespace!r} is not a ROS namespace' in capsys.readouterr().err


def test_sigterm_stops_every_child_of_the_bring_up_and_finishes_its_bag(tmp_path):
    bag = tmp_path / 'run.mcap'
    command = [str(Path(sys.executable).parent / 'pulltoy'), 'graph', '--task', 'ball',
               '--episodes', '100000', '--isolated', '--workdir', str(tmp_path),
               '--bag', str(bag)]
    bringup = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True)
    try:
        read_until(bringup, 'ball 3 processes', timeout=120.0)  # the progress bar: it runs
        nodes = children_of(bringup.pid)
        assert len(nodes) == 4, nodes  # sim, pulltoy, learner, recorder
        bringup.send_signal(signal.SIGTERM)
        # What it printed since (read to the end, so a full pipe never blocks it) names a
        # child that exited on its own, with that child's log (one clean-clone run: exit 1).
        output, _ = bringup.communicate(timeout=20)
        assert bringup.returncode == 130, output[-4000:]
        deadline = time.monotonic() + 5
        while any(alive(pid) for pid in nodes) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(alive(pid) for pid in nodes)
        with bag.open('rb') as stream:
            summary = make_reader(stream).get_summary()
        assert summary is not None and summary.statistics.message_count > 0
    finally:
        if bringup.poll() is None:
            bringup.kill()
