"""The one ``main()`` of every node: a stop signal during start-up is a clean stop."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros

# The process sends itself a SIGINT, as a Ctrl-C during the start-up of a composed process
# would arrive: while the kernels compile, before the second node, or inside it before its
# first publisher. (With rclpy's own handler, the context was shut down there and the next
# create_* raised.) It starts with SIGINT ignored, as a background job of a script does
# (CI's, say): a stop handler that relied on the inherited one lost the first case's signal.
STOPS = {
    'while_compiling': ('import pulltoy_ros.nodes.base as base\n'
                        'base.compile_all_kernels = lambda log: os.kill(os.getpid(), '
                        'signal.SIGINT)\n'
                        'stopped_then_built = LearnerNode\n'),
    'between_nodes': ('def stopped_then_built():\n'
                      '    os.kill(os.getpid(), signal.SIGINT)\n'
                      '    return LearnerNode()\n'),
    'inside_a_node': ('create_publisher = Node.create_publisher\n'
                      'def stopping_create_publisher(self, *args, **kwargs):\n'
                      '    os.kill(os.getpid(), signal.SIGINT)\n'
                      '    return create_publisher(self, *args, **kwargs)\n'
                      'def stopped_then_built():\n'
                      '    Node.create_publisher = stopping_create_publisher\n'
                      '    return LearnerNode()\n'),
}


@pytest.mark.parametrize('stop', sorted(STOPS))
def test_a_stop_while_the_nodes_are_being_built_exits_0_without_a_traceback(ros_graph, stop):
    probe = ('import os, signal, sys\n'
             'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
             'from rclpy.node import Node\n'
             'from pulltoy_ros.nodes.base import run\n'
             'from pulltoy_ros.nodes.learner_node import LearnerNode\n'
             'from pulltoy_ros.nodes.pulltoy_node import PulltoyNode\n'
             f'{STOPS[stop]}'
             "sys.exit(run([PulltoyNode, stopped_then_built], ['prog']))\n")
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, env=ros_graph.env)
    assert 'Traceback' not in result.stderr, result.stderr
    assert result.returncode == 0, result.stderr


def test_a_node_whose_constructor_raised_is_freed_before_rclpy_shuts_down(ros_graph):
    # Its callbacks hold it in a reference cycle: without a collection, its rcl handles
    # would outlive the context (a clean-clone run once hung there after "refused to start").
    probe = ('import gc, sys, weakref\n'
             'import rclpy\n'
             'from pulltoy_ros.core.errors import ConfigError\n'
             'from pulltoy_ros.nodes import base\n'
             'from pulltoy_ros.nodes.pulltoy_node import PulltoyNode\n'
             'gc.disable()\n'  # as if no allocation triggered the collector in time
             'half_built = []\n'
             'class RefusingNode(PulltoyNode):\n'
             '    def __init__(self):\n'
             '        super().__init__()\n'
             '        half_built.append(weakref.ref(self))\n'
             "        raise ConfigError('refused on purpose')\n"
             'try_shutdown = rclpy.try_shutdown\n'
             'def reporting_try_shutdown(*args, **kwargs):\n'
             "    print('alive at shutdown:', half_built[0]() is not None, flush=True)\n"
             '    return try_shutdown(*args, **kwargs)\n'
             'base.rclpy.try_shutdown = reporting_try_shutdown\n'
             "sys.exit(base.run([RefusingNode], ['prog']))\n")
    result = subprocess.run([sys.executable, '-c', probe], capture_output=True, text=True,
                            timeout=120, env=ros_graph.env)
    assert result.returncode == 2, result.stderr
    assert 'refused to start: refused on purpose' in result.stderr
    assert 'alive at shutdown: False' in result.stdout, result.stdout + result.stderr
